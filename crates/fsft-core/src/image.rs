//! `Image<T>`: an owned `width × height` plane, row-major, allocated once and reused.

/// A row-major plane of `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Image<T> {
    width: usize,
    height: usize,
    data: Vec<T>,
}

impl<T: Copy + Default> Image<T> {
    /// A `width × height` plane of `T::default()`.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![T::default(); width * height],
        }
    }

    /// A plane from rows of equal length (for tests and doctests).
    ///
    /// # Panics
    /// When the rows differ in length.
    #[must_use]
    pub fn from_rows<const W: usize>(rows: &[[T; W]]) -> Self {
        Self {
            width: W,
            height: rows.len(),
            data: rows.iter().flatten().copied().collect(),
        }
    }

    /// Sets every value to `value`.
    pub fn fill(&mut self, value: T) {
        self.data.fill(value);
    }

    /// Makes this a `width × height` plane within the storage allocated at construction (no
    /// allocation), so one buffer serves regions of varying size. Values are unspecified after.
    ///
    /// # Panics
    /// When `width × height` exceeds the pixels the plane was built with.
    pub fn reshape(&mut self, width: usize, height: usize) {
        let n = width * height;
        assert!(
            n <= self.data.capacity(),
            "Image::reshape: {width}×{height} exceeds the {} pixels allocated",
            self.data.capacity()
        );
        self.data.resize(n, T::default());
        self.width = width;
        self.height = height;
    }
}

impl<T> Image<T> {
    /// Columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The values, row-major.
    #[must_use]
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// The values, row-major, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Row `y`.
    ///
    /// # Panics
    /// When `y >= height`.
    #[must_use]
    pub fn row(&self, y: usize) -> &[T] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// Whether `other` has the same size.
    #[must_use]
    pub fn same_size<U>(&self, other: &Image<U>) -> bool {
        self.width == other.width && self.height == other.height
    }
}

impl<T: Copy> Image<T> {
    /// The value at `(x, y)`.
    ///
    /// # Panics
    /// When out of bounds.
    #[must_use]
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> T {
        self.data[y * self.width + x]
    }

    /// Sets the value at `(x, y)`.
    ///
    /// # Panics
    /// When out of bounds.
    #[inline]
    pub fn set(&mut self, x: usize, y: usize, value: T) {
        self.data[y * self.width + x] = value;
    }
}

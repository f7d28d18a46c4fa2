//! The target template: an apodised occupancy patch and its normalized magnitude spectrum,
//! built at the first packet with enough events, moved towards confident matches by an EMA
//! (rate `η`) and rebuilt where the slow pathway's detection puts the target.

use crate::fast_path::spectrum::{Fft2d, NormalizedSpectrum};

/// The template patch and its spectrum.
#[derive(Clone, Debug)]
pub(crate) struct Template {
    patch: Vec<f32>,
    spectrum: NormalizedSpectrum,
}

impl Template {
    /// An empty template for `len`-sample patches (allocates both).
    pub(crate) fn with_len(len: usize) -> Self {
        Self {
            patch: vec![0.0; len],
            spectrum: NormalizedSpectrum::with_len(len),
        }
    }

    /// Forgets the spectrum (the next match needs a new template).
    pub(crate) fn clear(&mut self) {
        self.spectrum.clear();
    }

    /// Whether the spectrum can be correlated against.
    pub(crate) fn is_valid(&self) -> bool {
        self.spectrum.is_valid()
    }

    /// The correlation of `spectrum` with the template's.
    pub(crate) fn correlate(&self, spectrum: &[f32]) -> f32 {
        self.spectrum.correlate(spectrum)
    }

    /// Makes `patch` the template; `scratch` receives its magnitude spectrum on the way.
    pub(crate) fn set(&mut self, patch: &[f32], fft: &mut Fft2d, scratch: &mut [f32]) {
        self.patch.copy_from_slice(patch);
        self.refresh(fft, scratch);
    }

    /// Moves the template towards `patch` at rate `eta`: `t ← (1 − η)·t + η·patch`.
    pub(crate) fn blend(&mut self, patch: &[f32], eta: f32, fft: &mut Fft2d, scratch: &mut [f32]) {
        for (t, c) in self.patch.iter_mut().zip(patch) {
            *t = (1.0 - eta) * *t + eta * c;
        }
        self.refresh(fft, scratch);
    }

    /// Recomputes the spectrum from the patch.
    fn refresh(&mut self, fft: &mut Fft2d, scratch: &mut [f32]) {
        fft.magnitude(&self.patch, scratch);
        self.spectrum.set(scratch);
    }
}

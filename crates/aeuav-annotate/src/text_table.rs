//! Text tables as annotators and trackers write them: keyframe files (`t_us,cx,cy,w,h`, AE-UAV
//! `<record>.txt`) and frame-indexed boxes (got10k / OTB / pytracking `groundtruth.txt` and
//! results), read through the `csv` crate.
//!
//! These files are not one-delimiter CSV: OTB and got10k ground truth comes with commas, tabs
//! or runs of spaces, and some files mix them (`1, 2,\t3 4`). So the dialect is the workspace's
//! CSV dialect (`aeuav_eval::results`) with a tolerant field split:
//!
//! - the csv crate reads the records: lines end at `\n` (a `\r` before it is trimmed away, so
//!   CRLF reads as LF), a UTF-8 byte-order mark at the start of the file is dropped, lines that
//!   start with `#` are comments, blank lines are skipped, fields may be quoted (RFC 4180);
//! - each row carries its 1-based line, counted here from the byte offset where the record ends
//!   (the csv crate's own record positions are those of the end of the record before, ahead of
//!   the comments and blank lines it skipped); a quoted field over several lines is named by its
//!   last line;
//! - the delimiter handed to the csv crate is sniffed from the first data line (the first of
//!   `,` `;` `\t` space it holds), so quoted fields work in whichever of them a file uses;
//! - within each field the other separators still split (and empty pieces are dropped), so a
//!   file that mixes them, or pads with spaces, reads as before;
//! - a line whose first field starts with `#` after leading whitespace is a comment too, and a
//!   byte-order mark at the start of any line is dropped (as the line readers before did).
//!
//! Memory: the lines before the first data line are held once for the sniff; after that one
//! record at a time.

use std::collections::VecDeque;
use std::io::{BufRead, Cursor, Read};

/// The most bytes read before the first data line (a line without a newline, or comments).
pub const MAX_PREFIX_BYTES: u64 = 16 << 20;

/// Which characters separate fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Separators {
    /// Commas and whitespace (keyframe files).
    CommaOrWhitespace,
    /// Commas, semicolons and whitespace (frame-indexed boxes).
    CommaSemicolonOrWhitespace,
}

impl Separators {
    fn contains(self, c: char) -> bool {
        c == ',' || c.is_whitespace() || (c == ';' && self == Self::CommaSemicolonOrWhitespace)
    }

    /// The csv delimiter for a data line: the first of `,` `;` `\t` space it holds (`,` when
    /// it holds none).
    fn sniff(self, line: &str) -> u8 {
        [b',', b';', b'\t', b' ']
            .into_iter()
            .filter(|&d| self.contains(char::from(d)))
            .find(|&d| line.as_bytes().contains(&d))
            .unwrap_or(b',')
    }
}

/// Why a table could not be read.
#[derive(Debug)]
pub enum TableError {
    /// The input failed.
    Io(std::io::Error),
    /// A record is not text (invalid UTF-8) or not a record.
    Malformed {
        /// 1-based line where the record starts.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// One data row: its 1-based line and its fields (none empty).
#[derive(Debug, PartialEq, Eq)]
pub struct Row<'a> {
    /// 1-based line where the row starts.
    pub line: usize,
    /// The fields, in order.
    pub fields: Vec<&'a str>,
}

/// A text table read row by row (see the module docs).
pub struct TextTable<R> {
    reader: csv::Reader<NewlineOffsets<std::io::Chain<Cursor<Vec<u8>>, R>>>,
    record: csv::StringRecord,
    separators: Separators,
    /// Newlines before the last record read.
    lines_before: usize,
}

/// A reader that notes the byte offset of every `\n` it passes on, until [`TextTable`] has
/// counted it (so only the csv crate's read-ahead is held).
struct NewlineOffsets<R> {
    inner: R,
    offset: u64,
    newlines: VecDeque<u64>,
}

impl<R: Read> Read for NewlineOffsets<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let start = self.offset;
        self.newlines.extend(
            buf[..n]
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b == b'\n')
                .map(|(i, _)| start + i as u64),
        );
        self.offset += n as u64;
        Ok(n)
    }
}

impl<R: BufRead> TextTable<R> {
    /// Reads up to the first data line of `input` to sniff the delimiter.
    ///
    /// # Errors
    /// [`TableError::Io`] when `input` fails.
    pub fn new(mut input: R, separators: Separators) -> Result<Self, TableError> {
        let mut prefix = Vec::new();
        let mut lines = 0;
        let delimiter = loop {
            lines += 1;
            let start = prefix.len();
            let limit = (MAX_PREFIX_BYTES + 1).saturating_sub(start as u64);
            if (&mut input)
                .take(limit)
                .read_until(b'\n', &mut prefix)
                .map_err(TableError::Io)?
                == 0
            {
                break b',';
            }
            if prefix.len() as u64 > MAX_PREFIX_BYTES {
                return Err(TableError::Malformed {
                    line: lines,
                    message: format!(
                        "no data line in the first {MAX_PREFIX_BYTES} bytes (the table's limit \
                         on a line, comments and blank lines before the first row)"
                    ),
                });
            }
            let line = String::from_utf8_lossy(&prefix[start..]);
            let text = line.trim().trim_start_matches('\u{feff}').trim();
            if !(text.is_empty() || text.starts_with('#')) {
                break separators.sniff(text);
            }
        };
        let reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(delimiter)
            .terminator(csv::Terminator::Any(b'\n'))
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(NewlineOffsets {
                inner: Cursor::new(prefix).chain(input),
                offset: 0,
                newlines: VecDeque::new(),
            });
        Ok(Self {
            reader,
            record: csv::StringRecord::new(),
            separators,
            lines_before: 0,
        })
    }

    /// The 1-based line of the record just read: the line of its last byte (records come in
    /// order).
    fn line_of_record(&mut self) -> usize {
        let byte = self.reader.position().byte().saturating_sub(1);
        let newlines = &mut self.reader.get_mut().newlines;
        while newlines.front().is_some_and(|&n| n < byte) {
            newlines.pop_front();
            self.lines_before += 1;
        }
        self.lines_before + 1
    }

    /// The next row with data; `None` at the end.
    ///
    /// # Errors
    /// [`TableError::Io`] when the input fails, [`TableError::Malformed`] naming the line of a
    /// record that is not UTF-8.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, TableError> {
        loop {
            let more = match self.reader.read_record(&mut self.record) {
                Ok(more) => more,
                Err(e) => {
                    let line = self.line_of_record();
                    let message = e.to_string();
                    return Err(match e.into_kind() {
                        csv::ErrorKind::Io(io) => TableError::Io(io),
                        _ => TableError::Malformed { line, message },
                    });
                }
            };
            if !more {
                return Ok(None);
            }
            if self.pieces().next().is_some_and(|f| !f.starts_with('#')) {
                break;
            }
        }
        let line = self.line_of_record();
        // A number table has no field over several lines: such a field is an unbalanced
        // quote, which would take the rows after it into one record.
        if self.record.iter().any(|field| field.contains('\n')) {
            return Err(TableError::Malformed {
                line,
                message: "a quoted field runs over several lines (an unbalanced `\"`?)".into(),
            });
        }
        Ok(Some(Row {
            line,
            fields: self.pieces().collect(),
        }))
    }

    /// The non-empty pieces of the current record's fields split at every separator, a
    /// byte-order mark before the first dropped.
    fn pieces(&self) -> impl Iterator<Item = &str> {
        let separators = self.separators;
        self.record
            .iter()
            .enumerate()
            .flat_map(move |(i, field)| {
                let field = if i == 0 {
                    field.trim_start_matches('\u{feff}')
                } else {
                    field
                };
                field.split(move |c| separators.contains(c))
            })
            .filter(|f| !f.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unbalanced_quote_is_an_error_not_the_rest_of_the_file() {
        let text = "0,1,2,3,4,\"x\n1000,1,2,3,4\n2000,1,2,3,4\n";
        let mut table = TextTable::new(text.as_bytes(), Separators::CommaOrWhitespace).unwrap();
        match table.next_row() {
            Err(TableError::Malformed { message, .. }) => {
                assert!(message.contains("unbalanced"), "{message}");
            }
            other => panic!("expected an error, got {other:?}"),
        }
    }

    #[test]
    fn a_endless_first_line_is_refused_at_the_limit() {
        let endless = std::io::repeat(b'0').take(MAX_PREFIX_BYTES + 10);
        let input = std::io::BufReader::new(endless);
        match TextTable::new(input, Separators::CommaOrWhitespace) {
            Err(TableError::Malformed { line, message }) => {
                assert_eq!(line, 1);
                assert!(message.contains("no data line"), "{message}");
            }
            Err(e) => panic!("expected the limit, got {e:?}"),
            Ok(_) => panic!("expected the limit"),
        }
    }

    /// Every data row of `text`, as (line, fields).
    fn rows(text: &str, separators: Separators) -> Vec<(usize, Vec<String>)> {
        let mut table = TextTable::new(text.as_bytes(), separators).expect("in memory");
        let mut out = Vec::new();
        while let Some(row) = table.next_row().expect("valid") {
            out.push((
                row.line,
                row.fields.iter().map(|f| (*f).to_owned()).collect(),
            ));
        }
        out
    }

    /// The line readers' rule before the csv crate: per line, a byte-order mark and surrounding
    /// whitespace dropped, `#` lines and blank lines skipped, split at every separator.
    fn by_hand(text: &str, separators: Separators) -> Vec<(usize, Vec<String>)> {
        text.split('\n')
            .enumerate()
            .filter_map(|(i, line)| {
                let line = line.trim().trim_start_matches('\u{feff}').trim();
                if line.is_empty() || line.starts_with('#') {
                    return None;
                }
                let fields = line
                    .split(|c| separators.contains(c))
                    .filter(|f| !f.is_empty())
                    .map(str::to_owned)
                    .collect();
                Some((i + 1, fields))
            })
            .collect()
    }

    const TABLE: [(&str, &str); 16] = [
        ("comma", "1,2,3,4\n5,6,7,8\n"),
        ("tab", "1\t2\t3\t4\n5\t6\t7\t8\n"),
        ("one space", "1 2 3 4\n"),
        ("runs of spaces", "  1   2  3    4  \n"),
        ("comma and space", "1, 2, 3, 4\n"),
        ("mixed in a line", "1,\t2 3\t 4\n"),
        ("mixed across lines", "1 2 3 4\n5,6,7,8\n9\t10\t11\t12\n"),
        ("byte-order mark", "\u{feff}1,2,3,4\n"),
        ("byte-order mark then space", "\u{feff} 1 2 3 4\n"),
        ("CRLF", "1,2,3,4\r\n5,6,7,8\r\n\r\n"),
        (
            "comments and blanks",
            "# a comment\n\n   \n  # indented\n1,2,3,4\n# mid\n\n5 6 7 8\n",
        ),
        ("header", "t_us,cx,cy,w,h\n0,10,20,4,6\n"),
        ("no final newline", "frame x y w h\n1 2 3 4 5"),
        ("byte-order mark mid-file", "1,2,3,4\n\u{feff}5,6,7,8\n"),
        ("semicolons", "1;2;3;4\n5; 6 ;7;8\n"),
        (
            "header, tabs, CRLF, comments",
            "\u{feff}# k\r\nt_us\tcx\tcy\tw\th\r\n\r\n0\t1\t2\t3\t4\r\n",
        ),
    ];

    #[test]
    fn reads_every_layout_as_the_line_split_did() {
        for separators in [
            Separators::CommaOrWhitespace,
            Separators::CommaSemicolonOrWhitespace,
        ] {
            for (name, text) in TABLE {
                assert_eq!(
                    rows(text, separators),
                    by_hand(text, separators),
                    "{name}: {text:?}"
                );
            }
        }
    }

    #[test]
    fn semicolons_separate_only_frame_indexed_boxes() {
        let text = "1;2;3;4\n";
        assert_eq!(
            rows(text, Separators::CommaSemicolonOrWhitespace)[0].1,
            ["1", "2", "3", "4"]
        );
        assert_eq!(rows(text, Separators::CommaOrWhitespace)[0].1, ["1;2;3;4"]);
    }

    #[test]
    fn quoted_fields_are_unquoted_in_the_sniffed_delimiter() {
        assert_eq!(
            rows("\"t_us\",\"cx\"\n\"1\",2\n", Separators::CommaOrWhitespace),
            [
                (1, vec!["t_us".into(), "cx".into()]),
                (2, vec!["1".into(), "2".into()])
            ]
        );
        assert_eq!(
            rows("\"1\"\t\"2\"\n", Separators::CommaOrWhitespace)[0].1,
            ["1", "2"]
        );
    }

    #[test]
    fn lines_count_comments_blanks_and_crlf() {
        let text = "# c\r\n\r\n1,2\r\n\r\n# d\r\n3,4\r\n";
        let lines: Vec<usize> = rows(text, Separators::CommaOrWhitespace)
            .into_iter()
            .map(|(line, _)| line)
            .collect();
        assert_eq!(lines, [3, 6]);
    }

    #[test]
    fn invalid_utf8_names_its_line() {
        let text: &[u8] = b"1,2,3,4\n5,\xff,7,8\n";
        let mut table = TextTable::new(text, Separators::CommaOrWhitespace).expect("in memory");
        assert!(table.next_row().expect("first row").is_some());
        match table.next_row() {
            Err(TableError::Malformed { line, .. }) => assert_eq!(line, 2),
            other => panic!("expected a malformed record, got {other:?}"),
        }
    }

    #[test]
    fn an_empty_input_has_no_rows() {
        assert!(rows("", Separators::CommaOrWhitespace).is_empty());
        assert!(rows("# only\n\n", Separators::CommaOrWhitespace).is_empty());
    }
}

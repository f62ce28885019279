//! The two CSV inputs of the calibration tools: known points per camera
//! (`camera,x_mm,y_mm,z_mm,i_px,j_px`) and stereo pixel pairs (`il,jl,ir,jr`). Errors name
//! the line. Blank lines and lines starting with `#` are skipped; columns may come in any
//! order but must all be there, and no others.

use std::io::Read;

use crate::points::Correspondence;
use crate::stereo::Side;

/// What is wrong with a CSV input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CsvInputError {
    /// The input could not be read.
    #[error("cannot read CSV: {0}")]
    Read(String),
    /// The header lacks a column or has one too many.
    #[error("line {line}: header must have the columns {expected}; {problem}")]
    Header {
        line: u64,
        expected: &'static str,
        problem: String,
    },
    /// A row is not well-formed CSV or has the wrong number of fields.
    #[error("line {line}: malformed CSV: {message}")]
    Malformed { line: u64, message: String },
    /// A field that must be a number is not one.
    #[error("line {line}: column {column}: {value:?} is not a number")]
    NotANumber {
        line: u64,
        column: &'static str,
        value: String,
    },
    /// A number is NaN or infinite.
    #[error("line {line}: column {column}: {value:?} is not a finite number")]
    NonFinite {
        line: u64,
        column: &'static str,
        value: String,
    },
    /// A number far outside what a survey or a camera can give.
    #[error("line {line}: column {column}: {value} is implausible: {why}")]
    OutOfRange {
        line: u64,
        column: &'static str,
        value: f64,
        why: String,
    },
    /// The camera column names neither `left` nor `right`.
    #[error("line {line}: unknown camera {name:?} (expected left or right)")]
    UnknownCamera { line: u64, name: String },
    /// No data rows.
    #[error("CSV has no data rows")]
    Empty,
}

/// Calibration points read from CSV, per camera, with the line each came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CameraPoints {
    pub left: Vec<Correspondence>,
    pub left_lines: Vec<u64>,
    pub right: Vec<Correspondence>,
    pub right_lines: Vec<u64>,
}

impl CameraPoints {
    /// The points of one camera and their line numbers.
    pub fn side(&self, side: Side) -> (&[Correspondence], &[u64]) {
        match side {
            Side::Left => (&self.left, &self.left_lines),
            Side::Right => (&self.right, &self.right_lines),
        }
    }
}

/// One stereo pixel pair read from CSV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelPair {
    pub left_px: (f64, f64),
    pub right_px: (f64, f64),
    /// Line of the input it came from.
    pub line: u64,
}

pub const POINTS_HEADER: &str = "camera,x_mm,y_mm,z_mm,i_px,j_px";
pub const PAIRS_HEADER: &str = "il,jl,ir,jr";

/// Table reader: maps the required column names to their positions. The input is read
/// whole (calibration files are small) so that line numbers can be computed from byte
/// offsets: the csv reader's own line count skips blank lines.
struct Table {
    reader: csv::Reader<std::io::Cursor<Vec<u8>>>,
    newlines: Vec<u64>,
    columns: Vec<usize>,
}

impl Table {
    fn open(
        mut input: impl Read,
        names: &[&'static str],
        expected: &'static str,
    ) -> Result<Self, CsvInputError> {
        let mut bytes = Vec::new();
        input
            .read_to_end(&mut bytes)
            .map_err(|e| CsvInputError::Read(e.to_string()))?;
        let newlines = bytes
            .iter()
            .enumerate()
            .filter(|(_, b)| **b == b'\n')
            .map(|(i, _)| i as u64)
            .collect();
        let reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(std::io::Cursor::new(bytes));
        let mut table = Self {
            reader,
            newlines,
            columns: Vec::new(),
        };
        let headers = match table.reader.headers() {
            Ok(h) => h.clone(),
            Err(e) => return Err(table.csv_error(&e)),
        };
        let line = table.line_at(headers.position().map_or(0, |p| p.byte()));
        let header_err = |problem: String| CsvInputError::Header {
            line,
            expected,
            problem,
        };
        if headers.is_empty() || headers.iter().all(str::is_empty) {
            return Err(header_err("the input is empty".to_owned()));
        }
        for name in names {
            let at = headers
                .iter()
                .position(|h| h == *name)
                .ok_or_else(|| header_err(format!("column {name:?} is missing")))?;
            table.columns.push(at);
        }
        if let Some(extra) = headers.iter().find(|h| !names.contains(h)) {
            return Err(header_err(format!("unexpected column {extra:?}")));
        }
        Ok(table)
    }

    /// 1-based line of the record the reader reports at byte `offset`. The reader reports
    /// where it started looking, before the blank and comment lines it skipped, so step
    /// over those first.
    fn line_at(&self, offset: u64) -> u64 {
        let bytes = self.reader.get_ref().get_ref();
        let mut start = usize::try_from(offset)
            .unwrap_or(usize::MAX)
            .min(bytes.len());
        loop {
            let rest = &bytes[start..];
            let end = rest.iter().position(|&b| b == b'\n');
            let line = &rest[..end.unwrap_or(rest.len())];
            let skipped = line.is_empty() || line == b"\r" || line.first() == Some(&b'#');
            match end {
                Some(e) if skipped => start += e + 1,
                _ => break,
            }
        }
        1 + self.newlines.partition_point(|&n| n < start as u64) as u64
    }

    fn csv_error(&self, e: &csv::Error) -> CsvInputError {
        match e.kind() {
            csv::ErrorKind::Io(io) => CsvInputError::Read(io.to_string()),
            _ => CsvInputError::Malformed {
                line: self.line_at(e.position().map_or(0, |p| p.byte())),
                message: e.to_string(),
            },
        }
    }

    /// Next data row as (line, fields in `names` order).
    fn next_row(&mut self) -> Option<Result<(u64, Vec<String>), CsvInputError>> {
        let mut record = csv::StringRecord::new();
        match self.reader.read_record(&mut record) {
            Err(e) => Some(Err(self.csv_error(&e))),
            Ok(false) => None,
            Ok(true) => {
                let line = self.line_at(record.position().map_or(0, |p| p.byte()));
                if record.len() != self.columns.len() {
                    return Some(Err(CsvInputError::Malformed {
                        line,
                        message: format!(
                            "{} fields, the header has {}",
                            record.len(),
                            self.columns.len()
                        ),
                    }));
                }
                let fields = self
                    .columns
                    .iter()
                    .map(|&c| record.get(c).unwrap_or_default().to_owned())
                    .collect();
                Some(Ok((line, fields)))
            }
        }
    }
}

fn number(line: u64, column: &'static str, value: &str) -> Result<f64, CsvInputError> {
    let x: f64 = value.parse().map_err(|_| CsvInputError::NotANumber {
        line,
        column,
        value: value.to_owned(),
    })?;
    if !x.is_finite() {
        return Err(CsvInputError::NonFinite {
            line,
            column,
            value: value.to_owned(),
        });
    }
    Ok(x)
}

/// Largest |x|, |y| or |z| of a surveyed calibration point, mm: 100 m from the robot, the
/// farthest the stereo pair ranges ([`crate::MAX_RANGE_MM`]).
pub const MAX_SURVEY_MM: f64 = crate::stereo::MAX_RANGE_MM;

/// Refuse a coordinate (mm) or pixel (px) beyond `max`.
fn bounded(line: u64, column: &'static str, value: f64, max: f64) -> Result<f64, CsvInputError> {
    if value.abs() > max {
        let why = if column.ends_with("_mm") {
            format!("a surveyed point must be within ±{max} mm (100 m) of the robot")
        } else {
            format!("a pixel must be within ±{max} px")
        };
        return Err(CsvInputError::OutOfRange {
            line,
            column,
            value,
            why,
        });
    }
    Ok(value)
}

/// Read calibration points (`camera,x_mm,y_mm,z_mm,i_px,j_px`; camera `left` or `right`).
pub fn read_points_csv(input: impl Read) -> Result<CameraPoints, CsvInputError> {
    const NAMES: [&str; 6] = ["camera", "x_mm", "y_mm", "z_mm", "i_px", "j_px"];
    let mut table = Table::open(input, &NAMES, POINTS_HEADER)?;
    let mut out = CameraPoints::default();
    while let Some(row) = table.next_row() {
        let (line, f) = row?;
        let side = match f[0].to_ascii_lowercase().as_str() {
            "left" => Side::Left,
            "right" => Side::Right,
            _ => {
                return Err(CsvInputError::UnknownCamera {
                    line,
                    name: f[0].clone(),
                })
            }
        };
        let mut v = [0.0; 5];
        for k in 0..5 {
            let max = if k < 3 {
                MAX_SURVEY_MM
            } else {
                crate::stereo::MAX_PIXEL
            };
            let column = NAMES[k + 1];
            v[k] = bounded(line, column, number(line, column, &f[k + 1])?, max)?;
        }
        let c = Correspondence::new(v[0], v[1], v[2], v[3], v[4]);
        match side {
            Side::Left => {
                out.left.push(c);
                out.left_lines.push(line);
            }
            Side::Right => {
                out.right.push(c);
                out.right_lines.push(line);
            }
        }
    }
    if out.left.is_empty() && out.right.is_empty() {
        return Err(CsvInputError::Empty);
    }
    Ok(out)
}

/// Read stereo pixel pairs (`il,jl,ir,jr`).
pub fn read_pairs_csv(input: impl Read) -> Result<Vec<PixelPair>, CsvInputError> {
    const NAMES: [&str; 4] = ["il", "jl", "ir", "jr"];
    let mut table = Table::open(input, &NAMES, PAIRS_HEADER)?;
    let mut out = Vec::new();
    while let Some(row) = table.next_row() {
        let (line, f) = row?;
        let mut v = [0.0; 4];
        for k in 0..4 {
            v[k] = number(line, NAMES[k], &f[k])?;
        }
        out.push(PixelPair {
            left_px: (v[0], v[1]),
            right_px: (v[2], v[3]),
            line,
        });
    }
    Ok(out)
}

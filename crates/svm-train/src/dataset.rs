//! Labelled reachability datasets and their CSV files.
//!
//! A CSV file has a header; the columns `r,theta,h,lambda,psi,label` come first
//! (`label` is 1 for feasible, 0 for infeasible), optionally followed by the columns
//! of one [`Encoding`], each prefixed with `x_` (for other tools, e.g. the
//! scikit-learn comparison script). Reading uses the header's names and recomputes
//! encodings from the raw columns.

use crate::error::{Error, Result};
use feasibility_svm::{Encoding, MAX_ENCODED_DIM, RawFeatures};
use std::io::{BufRead, Write};
use std::path::Path;

/// Raw features and labels (`true` = feasible).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dataset {
    /// Features of each sample.
    pub features: Vec<RawFeatures>,
    /// Labels.
    pub labels: Vec<bool>,
}

impl Dataset {
    /// A dataset; both vectors of the same length, every feature finite.
    pub fn new(features: Vec<RawFeatures>, labels: Vec<bool>) -> Result<Self> {
        if features.len() != labels.len() {
            return Err(Error::DimensionMismatch {
                what: "labels",
                expected: features.len(),
                got: labels.len(),
            });
        }
        for (i, f) in features.iter().enumerate() {
            if let Some(c) = f.to_array().iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    sample: i,
                    column: c,
                });
            }
        }
        Ok(Self { features, labels })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.labels.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
    /// Number of feasible samples.
    pub fn n_feasible(&self) -> usize {
        self.labels.iter().filter(|&&l| l).count()
    }

    /// The encoded inputs, row-major (`enc.dim()` columns).
    pub fn encode(&self, enc: Encoding) -> Vec<f64> {
        let d = enc.dim();
        let mut out = Vec::with_capacity(self.len() * d);
        let mut buf = [0.0; MAX_ENCODED_DIM];
        for f in &self.features {
            enc.encode(f, &mut buf);
            out.extend_from_slice(&buf[..d]);
        }
        out
    }

    /// The samples at `indices`, in that order.
    pub fn subset(&self, indices: &[usize]) -> Dataset {
        Dataset {
            features: indices.iter().map(|&i| self.features[i]).collect(),
            labels: indices.iter().map(|&i| self.labels[i]).collect(),
        }
    }

    /// FNV-1a (64 bit) over the features' bits and the labels, as `fnv1a64:<hex>`.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |b: u8| {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        };
        for (f, l) in self.features.iter().zip(&self.labels) {
            for v in f.to_array() {
                v.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
            }
            eat(u8::from(*l));
        }
        format!("fnv1a64:{h:016x}")
    }

    /// Writes the CSV (see the module docs), with the columns of `encoding` appended
    /// when given.
    pub fn write_csv<W: Write>(&self, mut w: W, encoding: Option<Encoding>) -> std::io::Result<()> {
        write!(w, "r,theta,h,lambda,psi,label")?;
        if let Some(e) = encoding {
            for c in e.column_names() {
                write!(w, ",x_{c}")?;
            }
        }
        writeln!(w)?;
        let mut buf = [0.0; MAX_ENCODED_DIM];
        for (f, l) in self.features.iter().zip(&self.labels) {
            let a = f.to_array();
            write!(
                w,
                "{},{},{},{},{},{}",
                a[0],
                a[1],
                a[2],
                a[3],
                a[4],
                u8::from(*l)
            )?;
            if let Some(e) = encoding {
                let n = e.encode(f, &mut buf);
                for v in &buf[..n] {
                    write!(w, ",{v}")?;
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }

    /// Writes the CSV to a file.
    pub fn write_csv_file(&self, path: &Path, encoding: Option<Encoding>) -> Result<()> {
        let io = |source| Error::Io {
            path: path.display().to_string(),
            source,
        };
        let f = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(f);
        self.write_csv(&mut w, encoding).map_err(io)?;
        w.flush().map_err(io)
    }

    /// Reads a CSV (see the module docs); `name` is used in error messages.
    ///
    /// ```
    /// use svm_train::Dataset;
    /// let csv = "r,theta,h,lambda,psi,label\n0.5,0.1,0.2,0.3,0.4,1\n0.9,0,0,0,0,0\n";
    /// let d = Dataset::read_csv(csv.as_bytes(), "<doc>").unwrap();
    /// assert_eq!(d.len(), 2);
    /// assert_eq!(d.labels, vec![true, false]);
    /// let mut out = Vec::new();
    /// d.write_csv(&mut out, None).unwrap();
    /// assert_eq!(Dataset::read_csv(&out[..], "<doc>").unwrap(), d);
    /// ```
    pub fn read_csv<R: BufRead>(r: R, name: &str) -> Result<Self> {
        let err = |line: usize, why: String| Error::Csv {
            path: name.to_owned(),
            line,
            why,
        };
        let mut lines = r.lines();
        let header = match lines.next() {
            Some(h) => h.map_err(|e| err(1, e.to_string()))?,
            None => return Err(err(1, "empty file (no header)".into())),
        };
        let names: Vec<&str> = header.trim().split(',').map(str::trim).collect();
        let mut idx = [0usize; 6];
        for (slot, want) in idx
            .iter_mut()
            .zip(RawFeatures::NAMES.iter().chain(std::iter::once(&"label")))
        {
            *slot = names
                .iter()
                .position(|n| n == want)
                .ok_or_else(|| err(1, format!("header has no column `{want}`")))?;
        }
        let mut features = Vec::new();
        let mut labels = Vec::new();
        for (k, line) in lines.enumerate() {
            let ln = k + 2;
            let line = line.map_err(|e| err(ln, e.to_string()))?;
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.trim().split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(err(
                    ln,
                    format!("{} cells, header has {}", cells.len(), names.len()),
                ));
            }
            let mut a = [0.0; 5];
            for (v, &c) in a.iter_mut().zip(&idx[..5]) {
                *v = cells[c]
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(ln, format!("`{}` is not a finite number", cells[c])))?;
            }
            let label = match cells[idx[5]] {
                "1" | "true" => true,
                "0" | "false" | "-1" => false,
                other => return Err(err(ln, format!("label `{other}` is not 0 or 1"))),
            };
            features.push(RawFeatures::from_array(a));
            labels.push(label);
        }
        Ok(Self { features, labels })
    }

    /// Reads a CSV file.
    pub fn read_csv_file(path: &Path) -> Result<Self> {
        let f = std::fs::File::open(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::read_csv(std::io::BufReader::new(f), &path.display().to_string())
    }
}

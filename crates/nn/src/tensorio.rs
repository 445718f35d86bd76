//! Named f32 tensors with string metadata in safetensors files, written atomically and read
//! back with every shape, dtype and metadata key checked.

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Named tensors: `name → (shape, row-major f32 values)`.
pub type Tensors = BTreeMap<String, (Vec<usize>, Vec<f32>)>;

/// What can go wrong reading or writing a tensor file. Each error names the file.
#[derive(Debug, thiserror::Error)]
pub enum TensorIoError {
    /// The file system refused.
    #[error("{path}: {error}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error (in the message, not chained, so it is printed once).
        error: std::io::Error,
    },
    /// The bytes are not a valid safetensors file.
    #[error("{path}: not a valid safetensors file: {reason}")]
    Corrupt {
        /// File concerned.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// A required tensor is absent.
    #[error("{path}: tensor `{name}` is missing")]
    MissingTensor {
        /// File concerned.
        path: PathBuf,
        /// Tensor name.
        name: String,
    },
    /// A tensor has the wrong shape.
    #[error("{path}: tensor `{name}` has shape {found:?}, expected {expected:?}")]
    Shape {
        /// File concerned.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Shape required.
        expected: Vec<usize>,
        /// Shape in the file.
        found: Vec<usize>,
    },
    /// A tensor is not f32.
    #[error("{path}: tensor `{name}` has dtype {found}, expected F32")]
    Dtype {
        /// File concerned.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Dtype in the file.
        found: String,
    },
    /// A required metadata key is absent.
    #[error("{path}: metadata key `{key}` is missing")]
    MissingMeta {
        /// File concerned.
        path: PathBuf,
        /// Key.
        key: String,
    },
    /// A metadata value cannot be used.
    #[error("{path}: metadata `{key}` = {value:?}: {reason}")]
    BadMeta {
        /// File concerned.
        path: PathBuf,
        /// Key.
        key: String,
        /// Value in the file.
        value: String,
        /// Why it is rejected, with the allowed values.
        reason: String,
    },
}

/// Serialises named f32 tensors (`name → (shape, row-major values)`) and string metadata.
pub fn to_bytes(
    tensors: &Tensors,
    metadata: &BTreeMap<String, String>,
) -> Result<Vec<u8>, safetensors::SafeTensorError> {
    let bytes: Vec<(&String, &Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(name, (shape, data))| {
            (
                name,
                shape,
                data.iter().flat_map(|x| x.to_le_bytes()).collect(),
            )
        })
        .collect();
    let views = bytes
        .iter()
        .map(|(name, shape, data)| {
            Ok((
                name.as_str(),
                TensorView::new(Dtype::F32, shape.to_vec(), data)?,
            ))
        })
        .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
    let meta: HashMap<String, String> = metadata.clone().into_iter().collect();
    let mut bytes = safetensors::serialize(views, Some(meta))?;
    sort_header(&mut bytes);
    Ok(bytes)
}

/// Rewrites the JSON header of safetensors `bytes` with its keys sorted, in place.
///
/// `safetensors::serialize` takes the metadata as a `HashMap`, whose order differs from one
/// process to the next, so the same tensors saved twice gave different files. Sorted, the
/// same run writes the same bytes. The header keeps its length (same keys and values,
/// compact JSON either way) and its padding; anything unexpected leaves `bytes` as it is.
fn sort_header(bytes: &mut [u8]) {
    let Some(len) = bytes
        .get(..8)
        .and_then(|b| <[u8; 8]>::try_from(b).ok())
        .map(u64::from_le_bytes)
        .and_then(|n| usize::try_from(n).ok())
    else {
        return;
    };
    let Some(header) = bytes.get_mut(8..8 + len) else {
        return;
    };
    // serde_json's map is ordered by key (no `preserve_order` in this workspace).
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(header) else {
        return;
    };
    let Ok(sorted) = serde_json::to_vec(&value) else {
        return;
    };
    if sorted.len() <= header.len() {
        header[..sorted.len()].copy_from_slice(&sorted);
        header[sorted.len()..].fill(b' ');
    }
}

/// Writes `bytes` to `path` crash-safely (temporary file, fsync, rename, folder fsync;
/// see [`runfs::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TensorIoError> {
    runfs::write_atomic(path, bytes).map_err(|error| TensorIoError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Saves tensors and metadata to `path` (atomically).
pub fn save(
    path: &Path,
    tensors: &Tensors,
    metadata: &BTreeMap<String, String>,
) -> Result<(), TensorIoError> {
    let bytes = to_bytes(tensors, metadata).map_err(|e| TensorIoError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    write_atomic(path, &bytes)
}

/// A loaded tensor file: f32 tensors and metadata, with checked accessors.
#[derive(Clone, Debug)]
pub struct TensorFile {
    /// Where it came from (used in error messages).
    pub path: PathBuf,
    /// The metadata key/values.
    pub metadata: BTreeMap<String, String>,
    tensors: Tensors,
}

impl TensorFile {
    /// Reads and parses `path`; every tensor must be f32.
    pub fn load(path: &Path) -> Result<Self, TensorIoError> {
        // Bounded: a model or checkpoint that someone else sent may be any size.
        let bytes = limits::read_file(path).map_err(|e| TensorIoError::Io {
            path: path.to_path_buf(),
            error: e.into(),
        })?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses bytes; `path` is only used in error messages.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self, TensorIoError> {
        let corrupt = |e: safetensors::SafeTensorError| TensorIoError::Corrupt {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(corrupt)?;
        let st = SafeTensors::deserialize(bytes).map_err(corrupt)?;
        let metadata = header
            .metadata()
            .clone()
            .unwrap_or_default()
            .into_iter()
            .collect();
        let mut tensors = BTreeMap::new();
        for (name, view) in st.iter() {
            if view.dtype() != Dtype::F32 {
                return Err(TensorIoError::Dtype {
                    path: path.to_path_buf(),
                    name: name.to_string(),
                    found: format!("{:?}", view.dtype()),
                });
            }
            let data = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            tensors.insert(name.to_string(), (view.shape().to_vec(), data));
        }
        Ok(TensorFile {
            path: path.to_path_buf(),
            metadata,
            tensors,
        })
    }

    /// The values of tensor `name`, which must have shape `expected`.
    pub fn tensor(&self, name: &str, expected: &[usize]) -> Result<&[f32], TensorIoError> {
        let (shape, data) = self
            .tensors
            .get(name)
            .ok_or_else(|| TensorIoError::MissingTensor {
                path: self.path.clone(),
                name: name.to_string(),
            })?;
        if shape != expected {
            return Err(TensorIoError::Shape {
                path: self.path.clone(),
                name: name.to_string(),
                expected: expected.to_vec(),
                found: shape.clone(),
            });
        }
        Ok(data)
    }

    /// The shape of tensor `name`.
    pub fn shape(&self, name: &str) -> Result<&[usize], TensorIoError> {
        self.tensors
            .get(name)
            .map(|(s, _)| s.as_slice())
            .ok_or_else(|| TensorIoError::MissingTensor {
                path: self.path.clone(),
                name: name.to_string(),
            })
    }

    /// Names of all tensors, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.tensors.keys().map(String::as_str)
    }

    /// Metadata value for `key`.
    pub fn meta(&self, key: &str) -> Result<&str, TensorIoError> {
        self.metadata
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| TensorIoError::MissingMeta {
                path: self.path.clone(),
                key: key.to_string(),
            })
    }

    /// Metadata value for `key`, parsed.
    pub fn meta_parse<T: std::str::FromStr>(&self, key: &str) -> Result<T, TensorIoError>
    where
        T::Err: std::fmt::Display,
    {
        let value = self.meta(key)?;
        value
            .parse()
            .map_err(|e: T::Err| self.bad_meta(key, &e.to_string()))
    }

    /// A [`TensorIoError::BadMeta`] for `key` with the given reason.
    pub fn bad_meta(&self, key: &str, reason: &str) -> TensorIoError {
        TensorIoError::BadMeta {
            path: self.path.clone(),
            key: key.to_string(),
            value: self.metadata.get(key).cloned().unwrap_or_default(),
            reason: reason.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Tensors, BTreeMap<String, String>) {
        let mut t = BTreeMap::new();
        t.insert(
            "w".to_string(),
            (vec![2, 3], vec![1.0, -2.0, 3.5, 0.0, 1e-7, -0.25]),
        );
        let mut m = BTreeMap::new();
        m.insert("beta".to_string(), "0.5".to_string());
        (t, m)
    }

    /// Many metadata keys: a hash map's order would differ between two builds of the header
    /// (each `HashMap` draws its own seed), the sorted header does not.
    #[test]
    fn the_same_tensors_give_the_same_bytes() {
        let (t, _) = sample();
        let m: BTreeMap<String, String> = (0..40)
            .map(|k| (format!("key{k}"), format!("value{}", k * 7)))
            .collect();
        let first = to_bytes(&t, &m).unwrap();
        for _ in 0..5 {
            assert_eq!(to_bytes(&t, &m).unwrap(), first);
        }
        let n = u64::from_le_bytes(first[..8].try_into().unwrap()) as usize;
        let header = std::str::from_utf8(&first[8..8 + n]).unwrap();
        assert!(header.find("\"key0\"").unwrap() < header.find("\"key1\"").unwrap());
        assert!(header.starts_with("{\"__metadata__\""), "{header}");
        // Still a file the safetensors crate reads, with every value in place.
        let st = safetensors::SafeTensors::deserialize(&first).unwrap();
        assert_eq!(st.tensor("w").unwrap().shape(), &[2, 3]);
        let (_, meta) = safetensors::SafeTensors::read_metadata(&first).unwrap();
        assert_eq!(meta.metadata().as_ref().unwrap()["key39"], "value273");
    }

    #[test]
    fn round_trip_keeps_values_and_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/x.safetensors");
        let (t, m) = sample();
        save(&path, &t, &m).unwrap();
        let f = TensorFile::load(&path).unwrap();
        assert_eq!(f.tensor("w", &[2, 3]).unwrap(), t["w"].1.as_slice());
        assert_eq!(f.meta_parse::<f32>("beta").unwrap(), 0.5);
        assert!(
            std::fs::read_dir(path.parent().unwrap()).unwrap().count() == 1,
            "temp file left behind"
        );
    }

    #[test]
    fn errors_name_file_and_item() {
        let (t, m) = sample();
        let bytes = to_bytes(&t, &m).unwrap();
        let p = Path::new("model.safetensors");
        let f = TensorFile::from_bytes(p, &bytes).unwrap();
        let e = f.tensor("w", &[3, 2]).unwrap_err().to_string();
        assert!(
            e.contains("model.safetensors") && e.contains("`w`") && e.contains("[3, 2]"),
            "{e}"
        );
        let e = f.tensor("fc9.weight", &[1]).unwrap_err().to_string();
        assert!(e.contains("fc9.weight"), "{e}");
        let e = f.meta("T").unwrap_err().to_string();
        assert!(e.contains("`T`") && e.contains("model.safetensors"), "{e}");
        let e = TensorFile::from_bytes(p, &bytes[..bytes.len() - 3])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("model.safetensors") && e.contains("not a valid"),
            "{e}"
        );
    }
}

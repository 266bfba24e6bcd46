//! ONNX Runtime through `ort` (feature `onnx`).
//!
//! The runtime is loaded at run time (`ort`'s `load-dynamic`), from the
//! library inside the PyPI wheel `onnxruntime` (1.31 or newer; 1.32.0 is
//! the tested one): `ORT_DYLIB_PATH` if set, else a `.venv` in the current
//! folder or one of its parents (`.venv/lib/python3*/site-packages/
//! onnxruntime/capi/libonnxruntime.so*`), else an error that says how to
//! install it. Nothing is downloaded at build or run time.
//!
//! One ONNX Runtime environment exists per process (ONNX Runtime's rule);
//! it is created on first use. A [`Model`] is `Send + Sync`: runs are
//! serialised on an internal lock, so share one model per thread or keep
//! one model per camera thread for parallel runs.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;

use crate::error::{Error, Result};

fn runtime_err(context: impl Into<String>, source: impl Into<ort::Error>) -> Error {
    Error::Runtime {
        context: context.into(),
        source: source.into(),
    }
}

/// Finds ONNX Runtime's shared library, as the module docs describe.
///
/// # Errors
/// It is nowhere to be found; the message lists where it looked.
pub fn find_library() -> Result<PathBuf> {
    let mut tried = Vec::new();
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH") {
        let p = PathBuf::from(p);
        if p.is_file() {
            return Ok(p);
        }
        tried.push(format!("ORT_DYLIB_PATH={} (not a file)", p.display()));
    }
    let mut starts: Vec<PathBuf> = Vec::new();
    if let Ok(cwd) = std::env::current_dir() {
        starts.push(cwd);
    }
    if let Ok(exe) = std::env::current_exe()
        && let Some(d) = exe.parent()
    {
        starts.push(d.to_owned());
    }
    for start in starts {
        for dir in start.ancestors() {
            let venv = dir.join(".venv");
            tried.push(venv.display().to_string());
            if let Some(lib) = library_in_venv(&venv) {
                return Ok(lib);
            }
        }
    }
    Err(Error::RuntimeNotFound {
        tried: tried.join("; "),
    })
}

/// `VENV/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so.<version>`.
fn library_in_venv(venv: &Path) -> Option<PathBuf> {
    let lib = std::fs::read_dir(venv.join("lib")).ok()?;
    for py in lib.flatten() {
        if !py.file_name().to_string_lossy().starts_with("python3") {
            continue;
        }
        let capi = py.path().join("site-packages/onnxruntime/capi");
        let Ok(entries) = std::fs::read_dir(&capi) else {
            continue;
        };
        let mut found: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("libonnxruntime.so") && !n.contains("providers"))
            })
            .collect();
        found.sort();
        if let Some(p) = found.pop() {
            return Some(p);
        }
    }
    None
}

static ENVIRONMENT: OnceLock<ort::environment::Environment> = OnceLock::new();
/// Held while the environment is being created, so only one thread loads the library.
static CREATING: Mutex<()> = Mutex::new(());

/// The process's ONNX Runtime environment, loading the library on first use.
/// A failed attempt is not remembered: the next call looks again (after
/// `ORT_DYLIB_PATH` was set, for instance).
///
/// # Errors
/// The library is missing or cannot be loaded (too old, not ONNX Runtime).
pub fn environment() -> Result<&'static ort::environment::Environment> {
    if let Some(env) = ENVIRONMENT.get() {
        return Ok(env);
    }
    // A panic while creating leaves nothing half-made behind: the lock only
    // orders the attempts.
    let _creating = CREATING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(env) = ENVIRONMENT.get() {
        return Ok(env);
    }
    let path = find_library()?;
    let context = || format!("loading {}", path.display());
    let env = ort::init_from(&path)
        .map_err(Error::RuntimeLoad)?
        .with_name("hrc-perception")
        .with_telemetry(false)
        .build()
        .map_err(|e| runtime_err(context(), e))?;
    Ok(ENVIRONMENT.get_or_init(|| env))
}

/// Where a model runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Device {
    /// The CPU.
    #[default]
    Cpu,
    /// CUDA on GPU `n` (feature `cuda`); falls back to the CPU when the
    /// runtime has no CUDA.
    #[cfg(feature = "cuda")]
    #[cfg_attr(docsrs, doc(cfg(feature = "cuda")))]
    Cuda(i32),
    /// TensorRT on GPU `n`, then CUDA, then the CPU (feature `tensorrt`).
    #[cfg(feature = "tensorrt")]
    #[cfg_attr(docsrs, doc(cfg(feature = "tensorrt")))]
    TensorRt(i32),
}

/// How a model is loaded.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ModelOptions {
    /// Intra-op threads (0: ONNX Runtime's default).
    pub threads: usize,
    /// Where it runs.
    pub device: Device,
}

/// One output of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Its name in the model.
    pub name: String,
    /// Its shape.
    pub shape: Vec<usize>,
    /// Its values, row-major.
    pub data: Vec<f32>,
}

/// An ONNX model with its input/output names and metadata.
pub struct Model {
    session: Mutex<Session>,
    path: PathBuf,
    inputs: Vec<(String, Vec<i64>)>,
    outputs: Vec<(String, Vec<i64>)>,
    metadata: HashMap<String, String>,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("path", &self.path)
            .field("inputs", &self.inputs)
            .field("outputs", &self.outputs)
            .finish_non_exhaustive()
    }
}

impl Model {
    /// Loads a model file.
    ///
    /// # Errors
    /// ONNX Runtime is missing, or the file is not a model it can load.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        let path = path.as_ref().to_owned();
        let ctx = format!("loading {}", path.display());
        let env = environment()?;
        let e = |e: ort::Error<ort::session::builder::SessionBuilder>| {
            runtime_err(ctx.as_str(), ort::Error::<()>::from(e))
        };
        let mut b = Session::builder(env).map_err(|x| runtime_err(&ctx, x))?;
        b = b
            .with_optimization_level(GraphOptimizationLevel::All)
            .map_err(e)?;
        if options.threads > 0 {
            b = b.with_intra_threads(options.threads).map_err(e)?;
        }
        #[allow(unused_mut)]
        let mut providers: Vec<ort::ep::ExecutionProviderDispatch> = Vec::new();
        match options.device {
            Device::Cpu => {}
            #[cfg(feature = "cuda")]
            Device::Cuda(id) => providers.push(ort::ep::CUDA::default().with_device_id(id).build()),
            #[cfg(feature = "tensorrt")]
            Device::TensorRt(id) => {
                providers.push(ort::ep::TensorRT::default().with_device_id(id).build());
                #[cfg(feature = "cuda")]
                providers.push(ort::ep::CUDA::default().with_device_id(id).build());
            }
        }
        if !providers.is_empty() {
            b = b.with_execution_providers(providers).map_err(e)?;
        }
        let session = b
            .commit_from_file(&path)
            .map_err(|x| runtime_err(&ctx, x))?;
        let shape = |d: &ort::value::ValueType| {
            d.tensor_shape()
                .map(|s| s.iter().copied().collect())
                .unwrap_or_default()
        };
        let inputs = session
            .inputs()
            .iter()
            .map(|i| (i.name().to_owned(), shape(i.dtype())))
            .collect();
        let outputs = session
            .outputs()
            .iter()
            .map(|o| (o.name().to_owned(), shape(o.dtype())))
            .collect();
        let mut metadata = HashMap::new();
        if let Ok(md) = session.metadata() {
            for k in md.custom_keys().unwrap_or_default() {
                if let Some(v) = md.custom(&k) {
                    metadata.insert(k, v);
                }
            }
        }
        Ok(Self {
            session: Mutex::new(session),
            path,
            inputs,
            outputs,
            metadata,
        })
    }

    /// The model file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Input names and shapes (-1 for a dynamic dimension).
    #[must_use]
    pub fn inputs(&self) -> &[(String, Vec<i64>)] {
        &self.inputs
    }

    /// Output names and shapes.
    #[must_use]
    pub fn outputs(&self) -> &[(String, Vec<i64>)] {
        &self.outputs
    }

    /// A custom metadata value (e.g. ultralytics' `names`, `task`, `imgsz`).
    #[must_use]
    pub fn metadata(&self, key: &str) -> Option<&str> {
        self.metadata.get(key).map(String::as_str)
    }

    /// Runs the model on f32 inputs given by name, shape and data (borrowed,
    /// not copied), returning every output as f32.
    ///
    /// # Errors
    /// A shape that does not match the data, an input the model lacks, or an
    /// ONNX Runtime failure.
    pub fn run(&self, inputs: &[(&str, &[usize], &[f32])]) -> Result<Vec<Output>> {
        let ctx = || format!("running {}", self.path.display());
        let mut values = Vec::with_capacity(inputs.len());
        for (name, shape, data) in inputs {
            let n: usize = shape.iter().product();
            if n != data.len() {
                return Err(Error::Buffer {
                    what: "model input",
                    message: format!(
                        "'{name}': shape {shape:?} needs {n} values, got {}",
                        data.len()
                    ),
                });
            }
            let t = TensorRef::from_array_view((shape.to_vec(), *data))
                .map_err(|e| runtime_err(ctx(), e))?;
            values.push((name.to_string(), t));
        }
        self.run_tensors(values)
    }

    /// [`Model::run`] on `ndarray` inputs, handed to ONNX Runtime through
    /// `ort`'s own `ndarray` support: a standard-layout view is borrowed, any
    /// other layout (a slice with steps, permuted axes) is copied once into
    /// standard layout first.
    ///
    /// ```no_run
    /// use hrc_perception::ndarray::Array4;
    /// use hrc_perception::onnx::{Model, ModelOptions};
    ///
    /// let model = Model::load("yolo11n.onnx", &ModelOptions::default())?;
    /// let images = Array4::<f32>::zeros((1, 3, 640, 640));
    /// let outputs = model.run_arrays(&[("images", images.view().into_dyn())])?;
    /// let output0 = outputs[0].as_array()?; // [1, 84, 8400]
    /// # let _ = output0;
    /// # Ok::<(), hrc_perception::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`Model::run`].
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(all(feature = "onnx", feature = "ndarray"))))]
    pub fn run_arrays(
        &self,
        inputs: &[(&str, ndarray::ArrayViewD<'_, f32>)],
    ) -> Result<Vec<Output>> {
        let ctx = || format!("running {}", self.path.display());
        let standard: Vec<ndarray::CowArray<'_, f32, ndarray::IxDyn>> =
            inputs.iter().map(|(_, a)| a.as_standard_layout()).collect();
        let mut values = Vec::with_capacity(inputs.len());
        for ((name, _), array) in inputs.iter().zip(&standard) {
            let t = TensorRef::from_array_view(array.view()).map_err(|e| runtime_err(ctx(), e))?;
            values.push((name.to_string(), t));
        }
        self.run_tensors(values)
    }

    fn run_tensors(&self, values: Vec<(String, TensorRef<'_, f32>)>) -> Result<Vec<Output>> {
        let ctx = || format!("running {}", self.path.display());
        let mut session = self.session.lock().map_err(|_| Error::Poisoned {
            model: self.path.clone(),
        })?;
        let outputs = session
            .run(
                values
                    .iter()
                    .map(|(n, t)| (n.as_str(), t.view().into_dyn()))
                    .collect::<Vec<_>>(),
            )
            .map_err(|e| runtime_err(ctx(), e))?;
        let mut out = Vec::with_capacity(outputs.len());
        for (name, value) in outputs.iter() {
            let (shape, data) = value
                .try_extract_tensor::<f32>()
                .map_err(|e| runtime_err(ctx(), e))?;
            out.push(Output {
                name: name.to_owned(),
                shape: shape
                    .iter()
                    .map(|d| usize::try_from(*d).unwrap_or(0))
                    .collect(),
                data: data.to_vec(),
            });
        }
        Ok(out)
    }
}

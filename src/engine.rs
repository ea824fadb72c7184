//! One tessellation job on the backend that suits it, for callers that want a result in
//! host memory and no say in how it is made: the command line's `tessellate` and the
//! Python package. An [`Engine`] keeps its device and compiled kernels from one job to
//! the next.
//!
//! ```
//! use curvetess::engine::{Backend, Engine, Job};
//! let curves = [curvetess::Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap()];
//! let mut engine = Engine::new(Backend::Cpu, None);
//! let done = engine.run(&curves, &Job { samples: vec![3], ..Default::default() }).unwrap();
//! assert_eq!(done.tessellation.params, vec![0.0, 0.5, 1.0]);
//! assert_eq!(done.plan.backend, Backend::Cpu);
//! ```

use crate::Curve;
use crate::gpu::{ContextOptions, GpuContext, TessellateOptions, Tessellator};
use crate::packing::adaptive::{AdaptiveOptions, ClampReason, Tolerance};
use crate::real::Precision;
use crate::tessellate::{self, Request, Tessellation};
use std::sync::Arc;
use thiserror::Error;

/// Where a job runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// The fastest for the job ([`choose`]): cpu-parallel, but the gpu when a device is
    /// named or adaptive tessellation in f32 is asked for.
    #[default]
    Auto,
    /// Vulkan compute kernels (a GPU, or lavapipe), f32 or f64.
    Gpu,
    /// The f64 reference implementation, on one thread.
    Cpu,
    /// Every core of this machine: f32 or f64 uniform, f64 adaptive.
    CpuParallel,
}

impl Backend {
    /// Its name on the command line and in Python (`cpu-parallel`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::CpuParallel => "cpu-parallel",
        }
    }

    /// The backend of a name ([`Backend::name`]); `None` for any other text.
    pub fn from_name(name: &str) -> Option<Backend> {
        [
            Backend::Auto,
            Backend::Gpu,
            Backend::Cpu,
            Backend::CpuParallel,
        ]
        .into_iter()
        .find(|b| b.name() == name)
    }
}

/// The backend [`Backend::Auto`] runs a job on, and why. The result goes to host memory,
/// and there cpu-parallel runs at memory speed on every core. Measured on lavapipe (AMD
/// EPYC, 2 cores; BENCHMARKS.md, "Choosing a backend"): uniform cubics, the kernel alone
/// 2.4× slower than cpu-parallel and the device's start-up 0.1 s more; adaptive at 1e-3
/// and 1e-4 on 5,000 to 100,000 curves, whole runs within 5 % of each other or
/// cpu-parallel ahead (0.26 s against 0.63 s for 20,000 cubics at 1e-3). So:
/// cpu-parallel, but the gpu when a device is named or adaptive tessellation in f32 is
/// asked for (only the gpu has it).
///
/// ```
/// use curvetess::engine::{choose, Backend};
/// assert_eq!(choose(false, None, false).0, Backend::CpuParallel);
/// assert_eq!(choose(true, Some(curvetess::real::Precision::F32), false).0, Backend::Gpu);
/// assert_eq!(choose(false, None, true).0, Backend::Gpu);
/// ```
pub fn choose(
    adaptive: bool,
    precision: Option<Precision>,
    device_named: bool,
) -> (Backend, &'static str) {
    if device_named {
        (Backend::Gpu, "a device is named")
    } else if adaptive && precision == Some(Precision::F32) {
        (
            Backend::Gpu,
            "adaptive tessellation in f32 runs on the gpu only",
        )
    } else {
        (
            Backend::CpuParallel,
            "the fastest here for output to host memory",
        )
    }
}

/// What to compute: a uniform tessellation (`samples`), or an adaptive one within
/// `tolerance`.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// Sample count of each curve (uniform; ignored when `tolerance` is given).
    pub samples: Vec<u32>,
    /// 0 positions, 1 also first derivatives, 2 also second (uniform only).
    pub derivatives: u8,
    /// Adaptive tessellation within this tolerance (model units).
    pub tolerance: Option<Tolerance>,
    /// The precision asked for; `None`: f32 where the backend has it, else f64.
    pub precision: Option<Precision>,
    /// Uniform jobs whose output would need more bytes are refused before anything is
    /// allocated.
    pub max_output_bytes: u64,
}

impl Default for Job {
    fn default() -> Self {
        Job {
            samples: Vec::new(),
            derivatives: 0,
            tolerance: None,
            precision: None,
            max_output_bytes: tessellate::DEFAULT_MAX_OUTPUT_BYTES,
        }
    }
}

/// A job the chosen backend cannot do as asked.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum EngineError {
    /// The backend does not compute in the precision asked for.
    #[error("precision f32: {reason}")]
    PrecisionUnavailable {
        /// Why (`the cpu backend computes in f64`).
        reason: &'static str,
    },
    /// Derivatives are part of uniform tessellation only.
    #[error("derivatives: adaptive tessellation gives positions only")]
    AdaptiveDerivatives,
}

/// Where and how a job runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The backend (never [`Backend::Auto`]).
    pub backend: Backend,
    /// The precision.
    pub precision: Precision,
    /// Why this backend (`as asked`, or [`choose`]'s reason).
    pub why: &'static str,
    /// The device's name, for the gpu backend.
    pub device: Option<String>,
    /// A fallback from the gpu, if there was one.
    pub notes: Vec<String>,
}

/// A finished job.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The vertices.
    pub tessellation: Tessellation,
    /// Where and how it ran.
    pub plan: Plan,
    /// Adaptive curves whose tolerance is not guaranteed, and why.
    pub clamped: Vec<(usize, ClampReason)>,
}

impl Outcome {
    /// A line for each curve not within the tolerance.
    pub fn clamp_notes(&self) -> impl Iterator<Item = String> + '_ {
        self.clamped.iter().map(|(curve, reason)| {
            format!("curves[{curve}] is not within the tolerance ({reason:?})")
        })
    }

    /// What the caller may want to know: the plan's notes (a fallback from the gpu), then
    /// the curves not within the tolerance.
    pub fn notes(&self) -> Vec<String> {
        self.plan
            .notes
            .iter()
            .cloned()
            .chain(self.clamp_notes())
            .collect()
    }
}

/// Runs jobs, keeping the device, its kernels and the adaptive path's buffers across
/// them.
pub struct Engine {
    requested: Backend,
    device: Option<String>,
    device_named: bool,
    gpu: Option<Tessellator>,
}

impl Engine {
    /// An engine for `backend`; `device` names a Vulkan device (an index or part of its
    /// name; else [`crate::gpu::context::DEVICE_ENV`] or the first). A named device is a
    /// request for the gpu backend: not getting it is an error, never a silent fallback.
    /// Nothing is started until a job needs it.
    pub fn new(backend: Backend, device: Option<String>) -> Engine {
        let device_named =
            device.is_some() || std::env::var_os(crate::gpu::context::DEVICE_ENV).is_some();
        Engine {
            requested: backend,
            device,
            device_named,
            gpu: None,
        }
    }

    /// The backend asked for.
    pub fn backend(&self) -> Backend {
        self.requested
    }

    /// The device's tessellator, started on first use.
    fn gpu(&mut self) -> Result<&mut Tessellator, crate::Error> {
        if self.gpu.is_none() {
            let ctx = GpuContext::new(&ContextOptions {
                device: self.device.clone(),
                validation: None,
                ..Default::default()
            })?;
            self.gpu = Some(Tessellator::new(Arc::new(ctx))?);
        }
        Ok(self.gpu.as_mut().expect("started above"))
    }

    /// Decides where and in what precision `job` runs, starting the device if it is
    /// chosen (a failed start of a device the caller did not ask for falls back to
    /// cpu-parallel, with a note).
    pub fn plan(&mut self, job: &Job) -> Result<Plan, crate::Error> {
        let adaptive = job.tolerance.is_some();
        if adaptive && job.derivatives > 0 {
            return Err(EngineError::AdaptiveDerivatives.into());
        }
        let (mut backend, why) = match self.requested {
            Backend::Auto => choose(adaptive, job.precision, self.device_named),
            chosen => (chosen, "as asked"),
        };
        let mut notes = Vec::new();
        // Chosen for speed, not asked for: without a device cpu-parallel does it.
        let may_fall_back = self.requested == Backend::Auto && !self.device_named;
        if backend == Backend::Gpu {
            match self.gpu().map(|_| ()) {
                Ok(()) => {}
                Err(e) if may_fall_back => {
                    notes.push(format!(
                        "no GPU backend ({e}); using the cpu-parallel backend on {} threads",
                        crate::parallel::threads()
                    ));
                    backend = Backend::CpuParallel;
                }
                Err(e) => return Err(e),
            }
        }
        let f64_only = match backend {
            Backend::Cpu => Some("the cpu backend computes in f64"),
            Backend::CpuParallel if adaptive => {
                Some("adaptive tessellation on cpu-parallel computes in f64")
            }
            _ => None,
        };
        let precision = job.precision.unwrap_or(if f64_only.is_some() {
            Precision::F64
        } else {
            Precision::F32
        });
        if let (Some(reason), Precision::F32) = (f64_only, precision) {
            return Err(EngineError::PrecisionUnavailable { reason }.into());
        }
        let device = match (&self.gpu, backend) {
            (Some(gpu), Backend::Gpu) => Some(gpu.context().info().name.clone()),
            _ => None,
        };
        Ok(Plan {
            backend,
            precision,
            why,
            device,
            notes,
        })
    }

    /// Runs `job` on `curves`: [`Engine::plan`], then [`Engine::run_planned`].
    pub fn run(&mut self, curves: &[Curve], job: &Job) -> Result<Outcome, crate::Error> {
        let plan = self.plan(job)?;
        self.run_planned(curves, job, plan)
    }

    /// Runs `job` on `curves` as [`Engine::plan`] decided for it.
    pub fn run_planned(
        &mut self,
        curves: &[Curve],
        job: &Job,
        plan: Plan,
    ) -> Result<Outcome, crate::Error> {
        let (backend, precision) = (plan.backend, plan.precision);
        let mut clamped = Vec::new();
        let tessellation = match (&job.tolerance, backend) {
            (Some(tolerance), Backend::Gpu) => {
                let options = AdaptiveOptions {
                    precision,
                    tolerance: tolerance.clone(),
                };
                let out = self.gpu()?.tessellate_adaptive(curves, &options)?;
                clamped = out.clamped;
                out.tessellation
            }
            (Some(tolerance), _) => crate::parallel::adaptive_tessellation(
                curves,
                tolerance,
                backend == Backend::CpuParallel,
            )?,
            (None, _) => {
                let request = Request {
                    samples: job.samples.clone(),
                    derivatives: job.derivatives,
                    max_output_bytes: job.max_output_bytes,
                };
                tessellate::check_request(curves, &request)?;
                match backend {
                    Backend::Gpu => {
                        let options = TessellateOptions {
                            precision,
                            derivatives: job.derivatives,
                            ..Default::default()
                        };
                        self.gpu()?.tessellate(curves, &job.samples, &options)?
                    }
                    Backend::CpuParallel => crate::parallel::tessellate(
                        curves,
                        &job.samples,
                        precision,
                        job.derivatives,
                    )?,
                    _ => tessellate::tessellate(curves, &request)?,
                }
            }
        };
        Ok(Outcome {
            tessellation,
            plan,
            clamped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cubic() -> Curve {
        Curve::bezier(vec![
            vec![0.0, 0.0],
            vec![1.0, 2.0],
            vec![2.0, -1.0],
            vec![3.0, 0.0],
        ])
        .unwrap()
    }

    #[test]
    fn names_round_trip() {
        for b in [
            Backend::Auto,
            Backend::Gpu,
            Backend::Cpu,
            Backend::CpuParallel,
        ] {
            assert_eq!(Backend::from_name(b.name()), Some(b));
        }
        assert_eq!(Backend::from_name("GPU"), None);
    }

    #[test]
    fn auto_picks_cpu_parallel_for_host_output() {
        assert_eq!(
            choose(false, Some(Precision::F32), false).0,
            Backend::CpuParallel
        );
        assert_eq!(choose(true, None, false).0, Backend::CpuParallel);
        assert_eq!(
            choose(true, Some(Precision::F64), false).0,
            Backend::CpuParallel
        );
        assert_eq!(choose(true, Some(Precision::F32), false).0, Backend::Gpu);
        assert_eq!(choose(false, None, true).0, Backend::Gpu);
    }

    #[test]
    fn cpu_refuses_f32_and_adaptive_refuses_derivatives() {
        let mut engine = Engine::new(Backend::Cpu, None);
        let job = Job {
            samples: vec![8],
            precision: Some(Precision::F32),
            ..Default::default()
        };
        let e = engine.run(&[cubic()], &job).unwrap_err();
        assert_eq!(
            e.to_string(),
            "precision f32: the cpu backend computes in f64"
        );
        let job = Job {
            tolerance: Some(Tolerance::Uniform(1e-3)),
            derivatives: 1,
            ..Default::default()
        };
        assert!(matches!(
            engine.run(&[cubic()], &job),
            Err(crate::Error::Engine(EngineError::AdaptiveDerivatives))
        ));
    }

    #[test]
    fn cpu_backends_agree_with_the_reference() {
        let curves = [cubic()];
        let job = Job {
            samples: vec![17],
            derivatives: 2,
            precision: Some(Precision::F64),
            ..Default::default()
        };
        let reference = tessellate::tessellate(
            &curves,
            &Request {
                samples: vec![17],
                derivatives: 2,
                ..Default::default()
            },
        )
        .unwrap();
        let cpu = Engine::new(Backend::Cpu, None).run(&curves, &job).unwrap();
        assert_eq!(cpu.tessellation, reference);
        assert_eq!(
            (cpu.plan.backend, cpu.plan.precision),
            (Backend::Cpu, Precision::F64)
        );
        let parallel = Engine::new(Backend::CpuParallel, None)
            .run(&curves, &job)
            .unwrap();
        for (a, b) in parallel.tessellation.points.iter().zip(&reference.points) {
            assert!((*a - *b).length() < 1e-12, "{a} {b}");
        }
        let adaptive = Job {
            tolerance: Some(Tolerance::Uniform(1e-4)),
            ..Default::default()
        };
        let out = Engine::new(Backend::Auto, None)
            .run(&curves, &adaptive)
            .unwrap();
        assert_eq!(
            (out.plan.backend, out.plan.precision),
            (Backend::CpuParallel, Precision::F64)
        );
        assert!(out.tessellation.params.len() > 2 && out.notes().is_empty());
    }
}

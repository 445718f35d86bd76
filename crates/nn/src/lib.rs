//! `nn`: the small neural-network kernel of photonav.
//!
//! Dense layers with explicit forward and backward passes on the `gemm` crate, ReLU and tanh,
//! leaky integrate-and-fire neurons with surrogate-gradient backpropagation through time, a
//! fused Adam, Polyak averaging, the `W ≥ 0` projection, and safetensors I/O. No autograd: each
//! network calls its layers' `backward` in reverse order. Measured on the 2-core dev machine
//! this beats general frameworks on the small, fixed MLPs of TD3 (see DESIGN.md).
//!
//! Batches are row-major `[batch, features]` slices; weights are `[out, in]` like PyTorch.
//!
//! ```
//! use nn::{Adam, Dense, activation};
//! use rand::SeedableRng;
//!
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let mut layer = Dense::new(3, 2, true, &mut rng);
//! let mut adam = Adam::new(layer.params(), 1e-3);
//! let x = [0.5, -1.0, 2.0, 1.0, 0.0, -0.5]; // batch of 2
//! let mut y = [0.0; 4];
//! layer.forward(&x, 2, &mut y);
//! activation::relu(&mut y);
//! // loss = Σ y: dL/dy = 1 where the ReLU passed
//! let mut dy = [1.0; 4];
//! activation::relu_backward(&y, &mut dy);
//! layer.zero_grad();
//! layer.backward(&x, &dy, 2, None);
//! adam.step(layer.params_mut());
//! ```

pub mod activation;
pub mod adam;
pub mod dense;
pub mod lif;
pub mod matmul;
pub mod matvec;
pub mod param;
pub mod polyak;
pub mod tensorio;

pub use adam::Adam;
pub use dense::Dense;
pub use lif::{Lif, Surrogate};
pub use matvec::{MatVec, SimdLevel, simd_level};
pub use param::Param;
pub use polyak::{polyak, polyak_params};
pub use tensorio::{TensorFile, TensorIoError};

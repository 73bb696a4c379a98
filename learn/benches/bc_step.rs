//! One behaviour-cloning step of the reference probe model, the same model as
//! the PyTorch peer (`shared/reference/peers/train/bc_step_bench.py`):
//! 8 sequences × 64 steps of 4×64×64 RGB-D; 3 × [Conv2d(k3, s2, p1) + ReLU]
//! 4→32→32→32; Linear(2048, 512) + ReLU; previous-action Embedding(7, 32);
//! 2-layer GRU(544 → 512); Linear(512, 6); cross-entropy; Adam(2.5e-4).
//! One and two threads. `cargo bench -p homeseek-learn --bench bc_step`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

// An allocator that keeps freed memory for reuse, as PyTorch's caching
// allocator does: the step's activations (up to 64 MiB each) would
// otherwise be mapped, faulted in and unmapped every step.
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;
use homeseek_learn::layers::{Conv2d, Embedding, Gru, Linear, Relu};
use homeseek_learn::loss::weighted_cross_entropy;
use homeseek_learn::optim::Adam;
use homeseek_learn::{Module, Param, Tensor};
use rand_core::SeedableRng;

const B: usize = 8;
const T: usize = 64;
const A: usize = 6;

struct Probe {
    c1: Conv2d,
    c2: Conv2d,
    c3: Conv2d,
    fc: Linear,
    emb: Embedding,
    gru: Gru,
    head: Linear,
}

impl Probe {
    fn params_mut(&mut self) -> Vec<&mut Param<f32>> {
        let mut v = Vec::new();
        v.extend(self.c1.params_mut());
        v.extend(self.c2.params_mut());
        v.extend(self.c3.params_mut());
        v.extend(self.fc.params_mut());
        v.extend(self.emb.params_mut());
        v.extend(self.gru.params_mut());
        v.extend(self.head.params_mut());
        v
    }

    /// zero_grad → forward → loss → backward; returns the loss.
    fn step(&mut self, obs: &Tensor, prev: &[usize], labels: &[usize], adam: &mut Adam) -> f64 {
        for p in self.params_mut() {
            p.grad.fill_zero();
        }
        let n = B * T;
        // The convolutions rectify in their output pass; their outputs then
        // mark the active units for the backward pass, which the next
        // convolution's `backward_through_relu` applies while each sample's
        // gradient is in cache. The linear layer's rectifiers work in place.
        let r1 = self.c1.forward_relu(obs).unwrap();
        let r2 = self.c2.forward_relu(&r1).unwrap();
        let r3 = self.c3.forward_relu(&r2).unwrap();
        let conv_out = r3.shape().to_vec();
        let flat = r3.reshape(vec![n, 2048]).unwrap();
        let mut fr = self.fc.forward(&flat).unwrap();
        Relu.forward_in_place(&mut fr);
        let e = self.emb.forward(prev).unwrap();
        let mut x = Tensor::zeros(vec![T, B, 544]);
        for i in 0..n {
            x.data_mut()[i * 544..][..512].copy_from_slice(&fr.data()[i * 512..][..512]);
            x.data_mut()[i * 544 + 512..][..32].copy_from_slice(&e.data()[i * 32..][..32]);
        }
        let masks = vec![1.0; n];
        let out = self
            .gru
            .forward(&x, &Tensor::zeros(vec![2, B, 512]), &masks)
            .unwrap();
        let y = Tensor::from_vec(vec![n, 512], out.output.data().to_vec()).unwrap();
        let z = self.head.forward(&y).unwrap();
        let logits = z.reshape(vec![T, B, A]).unwrap();
        let (loss, g) = weighted_cross_entropy(&logits, labels, &vec![1.0; n]).unwrap();
        let dz = g.reshape(vec![n, A]).unwrap();
        let dy = self.head.backward(&y, &dz).unwrap();
        let dout = dy.reshape(vec![T, B, 512]).unwrap();
        let (dx, _) = self
            .gru
            .backward(&out, &masks, &dout, &Tensor::zeros(vec![2, B, 512]))
            .unwrap();
        let (mut dfr, mut de) = (Tensor::zeros(vec![n, 512]), Tensor::zeros(vec![n, 32]));
        for i in 0..n {
            dfr.data_mut()[i * 512..][..512].copy_from_slice(&dx.data()[i * 544..][..512]);
            de.data_mut()[i * 32..][..32].copy_from_slice(&dx.data()[i * 544 + 512..][..32]);
        }
        self.emb.backward(prev, &de).unwrap();
        Relu.backward_in_place(&fr, &mut dfr).unwrap();
        let mut d3 = self.fc.backward(&flat, &dfr).unwrap();
        Relu.backward_in_place(&flat, &mut d3).unwrap();
        let d3 = d3.reshape(conv_out).unwrap();
        let d2 = self.c3.backward_through_relu(&r2, &d3).unwrap();
        let d1 = self.c2.backward_through_relu(&r1, &d2).unwrap();
        self.c1.backward_params_only(obs, &d1).unwrap();
        adam.step(&mut self.params_mut()).unwrap();
        loss
    }
}

fn bench(c: &mut Criterion) {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let mut probe = Probe {
        c1: Conv2d::new("cnn.0", 4, 32, 3, 2, 1, &mut rng).unwrap(),
        c2: Conv2d::new("cnn.2", 32, 32, 3, 2, 1, &mut rng).unwrap(),
        c3: Conv2d::new("cnn.4", 32, 32, 3, 2, 1, &mut rng).unwrap(),
        fc: Linear::new("cnn.7", 2048, 512, &mut rng),
        emb: Embedding::new("emb", A + 1, 32, &mut rng),
        gru: Gru::new("gru", 544, 512, 2, &mut rng),
        head: Linear::new("head", 512, A, &mut rng),
    };
    let count: usize = probe.params_mut().iter().map(|p| p.value.len()).sum();
    assert_eq!(
        count, 4_273_094,
        "the same parameter count as the PyTorch probe"
    );
    let obs = homeseek_learn::init::uniform(&mut rng, vec![B * T, 4, 64, 64], 0.5);
    let labels: Vec<usize> = (0..B * T).map(|i| (i * 7 + 3) % A).collect();
    let prev: Vec<usize> = (0..B * T)
        .map(|i| if i < B { A } else { labels[i - B] })
        .collect();
    let mut adam = Adam::new(2.5e-4);
    let mut g = c.benchmark_group("bc_step_probe");
    g.sample_size(10);
    g.throughput(Throughput::Elements((B * T) as u64));
    g.bench_function("train_step_1_thread", |b| {
        b.iter(|| probe.step(&obs, &prev, &labels, &mut adam))
    });
    // Two threads: faer's large products and the convolutions' batch.
    g.bench_function("train_step_2_threads", |b| {
        homeseek_learn::with_threads(2, || b.iter(|| probe.step(&obs, &prev, &labels, &mut adam)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

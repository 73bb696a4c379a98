//! safetensors checkpoints: round trips, mismatches, and Python's
//! `safetensors` package reading ours and writing what we read.

use std::process::Command;

use homeseek_learn::checkpoint::{load_safetensors, to_safetensors};
use homeseek_learn::layers::{Gru, Linear};
use homeseek_learn::schedule::{LinearDecay, OneCycle};
use homeseek_learn::{LearnError, Module, Param};
use rand_core::SeedableRng;

fn model(seed: u64) -> (Gru<f32>, Linear<f32>) {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    (
        Gru::new("rnn", 3, 4, 2, &mut rng),
        Linear::new("action", 4, 6, &mut rng),
    )
}

fn params(m: &(Gru<f32>, Linear<f32>)) -> Vec<&Param<f32>> {
    m.0.params().into_iter().chain(m.1.params()).collect()
}

#[test]
fn round_trip_and_mismatches() {
    let a = model(1);
    let bytes = to_safetensors(&params(&a)).unwrap();
    let mut b = model(2);
    {
        let mut ps: Vec<&mut Param<f32>> =
            b.0.params_mut()
                .into_iter()
                .chain(b.1.params_mut())
                .collect();
        load_safetensors(&bytes, &mut ps).unwrap();
    }
    for (x, y) in params(&a).iter().zip(params(&b)) {
        assert_eq!(x.value, y.value, "{}", x.name);
    }
    // A model with a different head: a clear error naming the tensor.
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let mut other = Linear::<f32>::new("action", 4, 9, &mut rng);
    let e = load_safetensors(&bytes, &mut other.params_mut())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("\"action.weight\" has shape [6, 4], the model expects [9, 4]"),
        "{e}"
    );
    let mut renamed = Linear::<f32>::new("policy", 4, 6, &mut rng);
    assert!(
        load_safetensors(&bytes, &mut renamed.params_mut())
            .unwrap_err()
            .to_string()
            .contains("no tensor \"policy.weight\"")
    );
    let mut head_only = model(4).1;
    assert!(
        load_safetensors(&bytes, &mut head_only.params_mut())
            .unwrap_err()
            .to_string()
            .contains("this model lacks")
    );
    assert!(matches!(
        load_safetensors(b"garbage", &mut head_only.params_mut()),
        Err(LearnError::Checkpoint(_))
    ));
    let dup = [&a.1.weight, &a.1.weight];
    assert!(
        to_safetensors(&dup)
            .unwrap_err()
            .to_string()
            .contains("two parameters")
    );
}

/// Runs a Python one-liner with `path` as its argument; its stdout.
fn python(script: &str, path: &std::path::Path) -> Vec<u8> {
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn python_has_safetensors() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import safetensors.numpy, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var_os("HOMESEEK_REQUIRE_PYTHON").is_none(),
            "HOMESEEK_REQUIRE_PYTHON is set but python3 cannot import safetensors and numpy"
        );
        eprintln!("skipping the Python interop check: `pip install safetensors numpy` to run it");
    }
    ok
}

#[test]
fn python_reads_ours_and_we_read_pythons() {
    if !python_has_safetensors() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("homeseek-st-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ours = dir.join("ours.safetensors");
    let a = model(5);
    std::fs::write(&ours, to_safetensors(&params(&a)).unwrap()).unwrap();
    let out = python(
        "import sys; from safetensors.numpy import load_file; t = load_file(sys.argv[1]); [print(k, v.dtype, repr(float(v.astype('float64').sum())), repr(float(v.flat[0])), *v.shape) for k, v in t.items()]",
        &ours,
    );
    // One line per tensor: name dtype sum first dims...
    let text = String::from_utf8(out).unwrap();
    let seen: std::collections::HashMap<&str, Vec<&str>> = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f[0], f[1..].to_vec())
        })
        .collect();
    assert_eq!(seen.len(), params(&a).len());
    for p in params(&a) {
        let f = seen
            .get(p.name.as_str())
            .unwrap_or_else(|| panic!("python lacks {}", p.name));
        let (dtype, sum, first): (&str, f64, f64) =
            (f[0], f[1].parse().unwrap(), f[2].parse().unwrap());
        let shape: Vec<usize> = f[3..].iter().map(|d| d.parse().unwrap()).collect();
        assert_eq!(shape, p.value.shape(), "{}", p.name);
        assert_eq!(dtype, "float32");
        let want: f64 = p.value.data().iter().map(|&v| v as f64).sum();
        assert!(
            (sum - want).abs() < 1e-9 * want.abs().max(1.0),
            "{}: {sum} vs {want}",
            p.name
        );
        assert_eq!(first as f32, p.value.data()[0]);
    }
    // Python writes a checkpoint for our head; we load it.
    let theirs = dir.join("theirs.safetensors");
    python(
        "import sys, numpy as np; from safetensors.numpy import save_file; save_file({'action.weight': np.arange(24, dtype=np.float32).reshape(6, 4) / 7, 'action.bias': np.full(6, -0.5, dtype=np.float32)}, sys.argv[1])",
        &theirs,
    );
    let mut head = model(6).1;
    load_safetensors(&std::fs::read(&theirs).unwrap(), &mut head.params_mut()).unwrap();
    assert_eq!(head.weight.value.data()[5], 5.0f32 / 7.0);
    assert!(head.bias.value.data().iter().all(|&b| b == -0.5));
    // Passed: nothing to look into.
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn schedules_follow_pytorch() {
    let d = LinearDecay {
        lr: 1e-3,
        total: 100,
    };
    assert_eq!(d.at(0), 1e-3);
    assert!((d.at(50) - 5e-4).abs() < 1e-15);
    assert_eq!(d.at(200), 0.0);
    // OneCycleLR(max_lr=1e-3, total_steps=100): starts at max/25, peaks at
    // step 29 (0.3·100 − 1), ends at max/25/1e4 on the last step.
    let c = OneCycle::new(1e-3, 100);
    assert!((c.at(0) - 4e-5).abs() < 1e-15);
    assert!((c.at(29) - 1e-3).abs() < 1e-15);
    assert!((c.at(99) - 4e-9).abs() < 1e-15);
    assert!(c.at(10) > c.at(5) && c.at(60) < c.at(40));
}

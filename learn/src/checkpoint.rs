//! Checkpoints as safetensors: each parameter under its PyTorch-style name
//! (`"rnn.weight_ih_l0"`), shape as in PyTorch, little-endian `f32`, so
//! Python's `safetensors` and PyTorch read them and the other way round.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::error::LearnError;
use crate::param::Param;

/// Serialises parameters (names must be unique).
pub fn to_safetensors(params: &[&Param<f32>]) -> Result<Vec<u8>, LearnError> {
    let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = params
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                p.value.shape().to_vec(),
                p.value
                    .data()
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect(),
            )
        })
        .collect();
    let mut names: Vec<&str> = bytes.iter().map(|b| b.0.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(LearnError::Checkpoint(format!(
            "two parameters are named {:?}",
            w[0]
        )));
    }
    let views = bytes
        .iter()
        .map(|(name, shape, data)| {
            TensorView::new(Dtype::F32, shape.clone(), data).map(|v| (name.as_str(), v))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| LearnError::Checkpoint(format!("{e}")))?;
    safetensors::serialize(views, None).map_err(|e| LearnError::Checkpoint(format!("{e}")))
}

/// Loads values into `params` by name: every parameter must be in the file
/// with its exact shape as `f32`; tensors the model does not have are an
/// error too (a checkpoint of another model).
pub fn load_safetensors(bytes: &[u8], params: &mut [&mut Param<f32>]) -> Result<(), LearnError> {
    let st = SafeTensors::deserialize(bytes)
        .map_err(|e| LearnError::Checkpoint(format!("not a safetensors file: {e}")))?;
    for p in params.iter_mut() {
        let t = st.tensor(&p.name).map_err(|_| {
            LearnError::Checkpoint(format!("the checkpoint has no tensor {:?}", p.name))
        })?;
        if t.dtype() != Dtype::F32 {
            return Err(LearnError::Checkpoint(format!(
                "{:?} is {:?}, expected F32",
                p.name,
                t.dtype()
            )));
        }
        if t.shape() != p.value.shape() {
            return Err(LearnError::Checkpoint(format!(
                "{:?} has shape {:?}, the model expects {:?}",
                p.name,
                t.shape(),
                p.value.shape()
            )));
        }
        for (v, b) in p.value.data_mut().iter_mut().zip(t.data().chunks_exact(4)) {
            *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
    }
    let known: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
    if let Some(extra) = st.names().into_iter().find(|n| !known.contains(n)) {
        return Err(LearnError::Checkpoint(format!(
            "the checkpoint has a tensor {extra:?} this model lacks"
        )));
    }
    Ok(())
}

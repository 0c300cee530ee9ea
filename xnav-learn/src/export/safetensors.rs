//! The safetensors format (a little-endian u64 header length, a JSON header naming each
//! tensor's dtype, shape and byte range, then the raw data), written directly: the format is a
//! page long, and PyTorch, JAX and the `safetensors` package read it.

use super::onnx::Tensor;

/// The bytes of a safetensors file holding `tensors` in order, with string `metadata`.
pub fn to_bytes(tensors: &[(String, Tensor)], metadata: &[(&str, String)]) -> Vec<u8> {
    let mut header = serde_json::Map::new();
    if !metadata.is_empty() {
        header.insert(
            "__metadata__".into(),
            metadata.iter().map(|(k, v)| (k.to_string(), serde_json::Value::String(v.clone()))).collect(),
        );
    }
    let mut offset = 0usize;
    for (name, t) in tensors {
        let end = offset + 4 * t.data.len();
        header.insert(
            name.clone(),
            serde_json::json!({ "dtype": "F32", "shape": t.shape, "data_offsets": [offset, end] }),
        );
        offset = end;
    }
    let mut text = serde_json::to_string(&header).expect("serializes");
    // The data starts 8-byte aligned, as the format recommends.
    while !(text.len() + 8).is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + offset);
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
    for (_, t) in tensors {
        for x in &t.data {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_names_each_tensor_s_byte_range_and_the_data_follows_aligned() {
        let a = Tensor { shape: vec![2], data: vec![1.0, 2.0] };
        let b = Tensor { shape: vec![1, 1], data: vec![-3.5] };
        let bytes = to_bytes(&[("a".into(), a), ("b".into(), b)], &[("format", "pt".into())]);
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert!((8 + n).is_multiple_of(8));
        let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        assert_eq!(header["b"]["data_offsets"], serde_json::json!([8, 12]));
        assert_eq!(header["__metadata__"]["format"], "pt");
        let data = &bytes[8 + n..];
        assert_eq!(f32::from_le_bytes(data[8..12].try_into().unwrap()), -3.5);
    }
}

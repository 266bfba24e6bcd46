//! ONNX model perception (work in progress).

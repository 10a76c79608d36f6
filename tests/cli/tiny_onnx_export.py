"""Shared by the make_tiny_*.py test-model scripts: export a torch module to
ONNX (opset 17, the TorchScript exporter where torch has both) with the
preprocessing metadata `synet calibrate` reads, checked by onnx.checker."""
import onnx
import torch

PREPROCESS = (('preprocess.channels', 'RGB'), ('preprocess.scale', '0.00392156863'),
              ('preprocess.mean', '0.485,0.456,0.406'), ('preprocess.std', '0.229,0.224,0.225'))


def export(model, example, path, input_name, output_name):
    export_kwargs = {'dynamo': False} if 'dynamo' in torch.onnx.export.__code__.co_varnames else {}
    torch.onnx.export(model, (example,), path, input_names=[input_name], output_names=[output_name],
                      opset_version=17, **export_kwargs)
    m = onnx.load(path)
    for k, v in PREPROCESS:
        m.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(m)
    onnx.save(m, path)

#!/usr/bin/python3
"""tools/export_groundingdino.py --triton-repo against the model's real I/O (the tiny stand-in).

For max_batch_size 0 and 2 it writes a repository, parses config.pbtxt (with the twin's parser),
and checks: platform pytorch_libtorch, 1/model.pt loads, the input names are forward()'s argument
names in order, tensors built from the declared data types and dims (a batch of 1 added when
max_batch_size > 0) run through the model, and the outputs' shapes and dtypes are the declared
ones, output i named <name>__i as the PyTorch backend wants; dynamic_batching iff batching.
    triton_export_test.py --export tools/export_groundingdino.py --model tiny_gdino.pt --twin kserve_twin.py
"""
import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile

import torch

TORCH_TYPES = {"TYPE_FP32": torch.float32, "TYPE_INT64": torch.int64, "TYPE_BOOL": torch.bool}


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def example(name, dtype, shape):
    if dtype == torch.bool:
        if name == "img_mask":
            t = torch.ones(shape, dtype=torch.bool)
            t[..., : shape[-2] // 2, : shape[-1] // 2] = False  # the frame at the top-left
            return t
        return torch.ones(shape, dtype=torch.bool)
    if dtype == torch.int64:
        return torch.full(shape, 101, dtype=torch.int64) if name == "input_ids" else torch.zeros(shape, dtype=dtype)
    return torch.zeros(shape, dtype=dtype)


def check(args, twin, max_batch):
    with tempfile.TemporaryDirectory() as repo:
        subprocess.run([sys.executable, args.export, "--torchscript", args.model, "--triton-repo", repo,
                        "--model-name", "m", "--width", "40", "--height", "24", "--text-length", "12",
                        "--max-batch-size", str(max_batch)], check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(repo, "m", "config.pbtxt"), encoding="utf-8") as f:
            text = f.read()
        cfg = twin.parse_pbtxt(text)
        if cfg.get("platform") != "pytorch_libtorch" or cfg.get("name") != "m":
            fail(f"platform/name: {cfg}")
        if cfg.get("max_batch_size") != max_batch:
            fail(f"max_batch_size {cfg.get('max_batch_size')} != {max_batch}")
        if ("dynamic_batching" in cfg) != (max_batch > 0):
            fail("dynamic_batching should be present exactly when max_batch_size > 0")
        module = torch.jit.load(os.path.join(repo, "m", "1", "model.pt"))
        arg_names = [a.name for a in module.forward.schema.arguments][1:]
        names = [t["name"] for t in cfg["input"]]
        if names != arg_names:
            fail(f"inputs {names} are not forward()'s arguments {arg_names}")
        batch = [1] if max_batch > 0 else []
        inputs = [example(t["name"], TORCH_TYPES[t["data_type"]], batch + [int(d) for d in t["dims"]])
                  for t in cfg["input"]]
        with torch.no_grad():
            outs = module(*inputs)
        if len(outs) != len(cfg["output"]):
            fail(f"{len(outs)} outputs, config declares {len(cfg['output'])}")
        for i, (t, o) in enumerate(zip(cfg["output"], outs)):
            if not t["name"].endswith(f"__{i}"):
                fail(f"output {i} is named {t['name']}, not <name>__{i}")
            want = batch + [int(d) for d in t["dims"]]
            if list(o.shape) != want or o.dtype != TORCH_TYPES[t["data_type"]]:
                fail(f"output {t['name']}: model gives {list(o.shape)} {o.dtype}, config declares {want} "
                     f"{t['data_type']}")
        print(f"ok: max_batch_size {max_batch}: config.pbtxt matches the model's {len(names)} inputs and "
              f"{len(outs)} outputs")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--export", required=True)
    ap.add_argument("--model", required=True)
    ap.add_argument("--twin", required=True)
    args = ap.parse_args()
    spec = importlib.util.spec_from_file_location("kserve_twin", args.twin)
    twin = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(twin)
    for max_batch in (0, 2):
        check(args, twin, max_batch)
    print("triton_export_test: ok")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Export GroundingDINO to the TorchScript file grasp-host's libtorch backend loads.

Run this where you have the GroundingDINO source and weights (it cannot run inside the GRASP
build: it needs the model code, transformers and the checkpoint):

    pip install -e /path/to/GroundingDINO        # IDEA-Research/GroundingDINO
    python tools/export_groundingdino.py \
        --config /path/to/GroundingDINO/groundingdino/config/GroundingDINO_SwinT_OGC.py \
        --checkpoint groundingdino_swint_ogc.pth \
        --out-dir models/gdino [--width 1333 --height 800 --text-length 64]

It writes into --out-dir:
    groundingdino.pt   TorchScript, forward(img, img_mask, input_ids, attention_mask, position_ids,
                       token_type_ids, text_token_mask) -> (logits [1,900,256], boxes [1,900,4])
    vocab.txt          the bert-base-uncased vocabulary the C++ WordPiece tokenizer reads
    gdino.json         the matching "gdino" config block for grasp-host
Then: grasp-host detect photo.jpg --query "pink bottle" --model models/gdino/groundingdino.pt

TRITON / KSERVE. With --triton-repo REPO it also writes a Triton model repository for the
pytorch_libtorch backend (REPO/<model-name>/1/model.pt and REPO/<model-name>/config.pbtxt: the
seven inputs by their forward() names, outputs logits__0 and boxes__1 as the backend names a
TorchScript's outputs, data types, dims, max_batch_size and dynamic_batching) that grasp-host's
"kserve" detector talks to. Start Triton on it with
    tritonserver --model-repository=REPO
(not tested by the GRASP authors: Triton does not install where GRASP is built; the tests run a
KServe v2 twin, tests/support/kserve_twin.py, on this same repository layout). --torchscript FILE
packages an existing export (e.g. groundingdino.pt) into a repository without the upstream code:
    python tools/export_groundingdino.py --torchscript models/gdino/groundingdino.pt \
        --triton-repo models/triton --width 1333 --height 800 --text-length 64
The default --max-batch-size 1 suits a trace made with a batch of 1 (shapes are baked in); the
dynamic batcher then still queues the robots' requests. A larger value needs a model whose batch
dimension is free.

WHICH REVISION. Written against IDEA-Research/GroundingDINO main (v0.1.0-alpha2 era code):
the GroundingDINO class whose forward(samples, targets=None, **kw) tokenizes captions itself,
with members bert (BertModelWarper), feat_map, backbone, input_proj, transformer, bbox_embed,
class_embed, and with bertwarper.generate_masks_with_special_tokens_and_transfer_map. The
files read were groundingdino/models/GroundingDINO/groundingdino.py (stored version 16292e1)
and ms_deform_attn.py (08bd3c2). It has NOT been run against real weights by the GRASP
authors (no weights or network where GRASP is built); the C++ side is tested against a tiny
stand-in with the same signature. If a later upstream revision renames those members, adapt
ExportWrapper.forward, which is a copy of the upstream forward minus the tokenizer.

PITFALLS this script handles (reported in upstream issues #46, #93, #363 and by the public
ONNX ports, e.g. hpc203/GroundingDINO-onnxrun export_onnx.py):
  * use_checkpoint=False and use_transformer_ckpt=False: torch.utils.checkpoint does not trace.
  * The tokenizer and NestedTensor inside forward() break tracing, so the wrapper takes the
    seven tensors and builds the NestedTensor from img and img_mask itself.
  * The custom MultiScaleDeformableAttention CUDA op (groundingdino._C) cannot be serialized;
    it is replaced by the pure-PyTorch grid_sample path on every device. Some revisions import
    groundingdino._C unconditionally: then the extension must be built (pip install -e)
    even though the export does not use it.
  * Shapes are FIXED: a trace bakes the feature-map sizes (spatial shapes, level start indices)
    in as constants, so one model takes one image shape and one text length L. Upstream's
    load_image resizes every frame keeping its aspect (RandomResize([800], max_size=1333):
    short side 800, long side <= 1333), so frame shapes vary. The export therefore takes a
    fixed WIDTHxHEIGHT CANVAS (default 1333x800: it holds every landscape frame at upstream's
    size; 1333x1333 holds portrait frames too) plus its mask, exactly as upstream pads a batch
    (util/misc.py nested_tensor_from_tensor_list): the frame at the top-left, zeros elsewhere,
    img_mask true on the padding. The mask reaches the backbone's feature masks, the sine
    position embedding and the deformable attention's valid ratios, so the padding does not
    change what the weights see of the frame and the boxes come out normalized to the frame.
    grasp-host resizes and pads as upstream (host/perception/include/grasp/perception/
    gdino_image.hpp); gdino.json carries the canvas and the text length. The eager-vs-traced
    check below runs a second image with a DIFFERENT frame extent in the mask, so a mask baked
    into the trace would be caught.
  * Trace on the device you will run on (--device cuda for a CUDA libtorch): tensors created
    inside forward get the tracing device baked in.
"""
import argparse
import json
import os
import shutil
import sys

import torch


def parse_args():
    ap = argparse.ArgumentParser(description="Export GroundingDINO to TorchScript for grasp-host")
    ap.add_argument("--config", help="GroundingDINO config .py (e.g. GroundingDINO_SwinT_OGC.py)")
    ap.add_argument("--checkpoint", help="weights .pth (e.g. groundingdino_swint_ogc.pth)")
    ap.add_argument("--out-dir", help="where groundingdino.pt, vocab.txt and gdino.json go")
    ap.add_argument("--torchscript", help="package this existing TorchScript export (needs --triton-repo; "
                                          "no --config/--checkpoint)")
    ap.add_argument("--triton-repo", help="also write a Triton model repository here")
    ap.add_argument("--model-name", default="groundingdino", help="the model's name in the Triton repository")
    ap.add_argument("--max-batch-size", type=int, default=1, help="config.pbtxt max_batch_size (0: no batching)")
    ap.add_argument("--width", type=int, default=1333, help="canvas width (C++ gdino.input_width)")
    ap.add_argument("--height", type=int, default=800, help="canvas height (C++ gdino.input_height)")
    ap.add_argument("--text-length", type=int, default=64,
                    help="fixed token count L, <= 256 (C++ gdino.text_length); captions are padded to it")
    ap.add_argument("--device", default="cpu", help="cpu or cuda: trace on the device you will run on")
    ap.add_argument("--caption", default="pink bottle . blue objects . metal things .",
                    help="caption used for the example inputs and the eager-vs-traced check")
    a = ap.parse_args()
    if a.torchscript and not a.triton_repo:
        ap.error("--torchscript needs --triton-repo")
    if not a.torchscript and not (a.config and a.checkpoint and a.out_dir):
        ap.error("--config, --checkpoint and --out-dir are required (or --torchscript with --triton-repo)")
    if a.max_batch_size < 0:
        ap.error("--max-batch-size must be >= 0")
    return a


def io_spec(width, height, text_length):
    """(name, data type, dims with a batch of 1) of the export's inputs and outputs, forward() order."""
    L = text_length
    inputs = [("img", "TYPE_FP32", [1, 3, height, width]), ("img_mask", "TYPE_BOOL", [1, height, width]),
              ("input_ids", "TYPE_INT64", [1, L]), ("attention_mask", "TYPE_BOOL", [1, L]),
              ("position_ids", "TYPE_INT64", [1, L]), ("token_type_ids", "TYPE_INT64", [1, L]),
              ("text_token_mask", "TYPE_BOOL", [1, L, L])]
    # The PyTorch backend names a TorchScript's outputs <name>__<index> (tuple position).
    outputs = [("logits__0", "TYPE_FP32", [1, 900, 256]), ("boxes__1", "TYPE_FP32", [1, 900, 4])]
    return inputs, outputs


def triton_config(model_name, width, height, text_length, max_batch_size):
    """config.pbtxt for the pytorch_libtorch backend. With max_batch_size > 0 the dims leave out
    the batch dimension, which Triton adds (and the v2 metadata shows as -1)."""
    inputs, outputs = io_spec(width, height, text_length)

    def block(kind, tensors):
        rows = []
        for name, dtype, dims in tensors:
            d = dims[1:] if max_batch_size > 0 else dims
            rows.append(f'  {{\n    name: "{name}"\n    data_type: {dtype}\n    dims: [ {", ".join(map(str, d))} ]\n  }}')
        return f"{kind} [\n" + ",\n".join(rows) + "\n]\n"

    text = f'name: "{model_name}"\nplatform: "pytorch_libtorch"\nmax_batch_size: {max_batch_size}\n'
    text += block("input", inputs) + block("output", outputs)
    if max_batch_size > 0:
        text += "dynamic_batching {\n  max_queue_delay_microseconds: 2000\n}\n"
    return text


def write_triton_repo(repo, model_name, torchscript_path, width, height, text_length, max_batch_size):
    version_dir = os.path.join(repo, model_name, "1")
    os.makedirs(version_dir, exist_ok=True)
    shutil.copy(torchscript_path, os.path.join(version_dir, "model.pt"))
    config_path = os.path.join(repo, model_name, "config.pbtxt")
    with open(config_path, "w", encoding="utf-8") as f:
        f.write(triton_config(model_name, width, height, text_length, max_batch_size))
    print(f"wrote the Triton model repository {repo}/{model_name} (config.pbtxt, 1/model.pt); "
          f"start it with: tritonserver --model-repository={repo}")


def load_model(config_path, checkpoint_path, device):
    from groundingdino.models import build_model
    from groundingdino.util.slconfig import SLConfig
    from groundingdino.util.utils import clean_state_dict

    args = SLConfig.fromfile(config_path)
    args.device = device
    args.use_checkpoint = False
    args.use_transformer_ckpt = False
    model = build_model(args)
    ckpt = torch.load(checkpoint_path, map_location="cpu")
    missing, unexpected = model.load_state_dict(clean_state_dict(ckpt["model"]), strict=False)
    if missing:
        print(f"warning: {len(missing)} missing keys in the checkpoint, e.g. {missing[:3]}", file=sys.stderr)
    return model.to(device).eval()


def force_pytorch_deformable_attention():
    """Route MultiScaleDeformableAttention through multi_scale_deformable_attn_pytorch."""
    from groundingdino.models.GroundingDINO import ms_deform_attn as msda

    class PurePyTorch:
        @staticmethod
        def apply(value, spatial_shapes, level_start_index, sampling_locations, attention_weights, im2col_step):
            return msda.multi_scale_deformable_attn_pytorch(value, spatial_shapes, sampling_locations,
                                                            attention_weights)

    msda.MultiScaleDeformableAttnFunction = PurePyTorch


class ExportWrapper(torch.nn.Module):
    """The upstream GroundingDINO.forward without the tokenizer; tensors in, tensors out."""

    def __init__(self, model):
        super().__init__()
        self.m = model

    def forward(self, img, img_mask, input_ids, attention_mask, position_ids, token_type_ids, text_token_mask):
        from groundingdino.util.misc import NestedTensor, inverse_sigmoid
        import torch.nn.functional as F

        m = self.m
        # Text: BERT sees the block-diagonal [L,L] mask (sub_sentence_present) and per-phrase
        # position ids; the fusion layers and the contrastive head see the [L] padding mask.
        bert_output = m.bert(input_ids=input_ids, attention_mask=text_token_mask,
                             token_type_ids=token_type_ids, position_ids=position_ids)
        encoded_text = m.feat_map(bert_output["last_hidden_state"])
        text_dict = {
            "encoded_text": encoded_text,
            "text_token_mask": attention_mask,
            "position_ids": position_ids,
            "text_self_attention_masks": text_token_mask,
        }
        # Image: the frame on the fixed canvas, img_mask true on the padding (upstream's NestedTensor).
        samples = NestedTensor(img, img_mask)
        features, poss = m.backbone(samples)
        srcs, masks = [], []
        for lvl, feat in enumerate(features):
            src, msk = feat.decompose()
            srcs.append(m.input_proj[lvl](src))
            masks.append(msk)
        if m.num_feature_levels > len(srcs):
            n = len(srcs)
            for lvl in range(n, m.num_feature_levels):
                src = m.input_proj[lvl](features[-1].tensors) if lvl == n else m.input_proj[lvl](srcs[-1])
                msk = F.interpolate(samples.mask[None].float(), size=src.shape[-2:]).to(torch.bool)[0]
                pos_l = m.backbone[1](NestedTensor(src, msk)).to(src.dtype)
                srcs.append(src)
                masks.append(msk)
                poss.append(pos_l)
        hs, reference, _, _, _ = m.transformer(srcs, masks, None, poss, None, None, text_dict)
        coords = []
        for layer_ref_sig, layer_bbox_embed, layer_hs in zip(reference[:-1], m.bbox_embed, hs):
            coords.append((layer_bbox_embed(layer_hs) + inverse_sigmoid(layer_ref_sig)).sigmoid())
        logits = m.class_embed[-1](hs[-1], text_dict)  # [1,900,256], -inf beyond the text
        return logits, coords[-1]


def example_text(tokenizer, caption, length):
    """The five text tensors, built with upstream's own tokenizer and mask builder. grasp's C++
    builds the same masks and position ids from the same token ids: perception_gdino_upstream_test
    compares them with a verbatim copy of this mask builder (tests/unit/host/perception/
    upstream_gdino_check.py). The token ids themselves are not compared there (no transformers)."""
    from groundingdino.models.GroundingDINO.bertwarper import generate_masks_with_special_tokens_and_transfer_map

    tok = tokenizer([caption], padding="max_length", max_length=length, truncation=False, return_tensors="pt")
    if tok["input_ids"].shape[1] != length:
        sys.exit(f"caption needs {tok['input_ids'].shape[1]} tokens; raise --text-length")
    specials = tokenizer.convert_tokens_to_ids(["[CLS]", "[SEP]", ".", "?"])
    if specials[:3] != [101, 102, 1012]:
        sys.exit(f"unexpected special token ids {specials}: not bert-base-uncased?")
    text_mask, position_ids, _ = generate_masks_with_special_tokens_and_transfer_map(tok, specials, tokenizer)
    return (tok["input_ids"], tok["attention_mask"].bool(), position_ids.long(), torch.zeros_like(tok["input_ids"]),
            text_mask.bool())


def main():
    a = parse_args()
    if not 1 <= a.text_length <= 256:
        sys.exit("--text-length must be in [1, 256]")
    if a.torchscript:
        write_triton_repo(a.triton_repo, a.model_name, a.torchscript, a.width, a.height, a.text_length,
                          a.max_batch_size)
        return
    os.makedirs(a.out_dir, exist_ok=True)
    device = torch.device(a.device)
    force_pytorch_deformable_attention()
    model = load_model(a.config, a.checkpoint, a.device)
    wrapper = ExportWrapper(model).eval()

    input_ids, attn, pos, types, tmask = [t.to(device) for t in example_text(model.tokenizer, a.caption, a.text_length)]
    mean = torch.tensor([0.485, 0.456, 0.406], device=device).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225], device=device).view(1, 3, 1, 1)
    def on_canvas(frame_w, frame_h):
        """A random frame_w x frame_h frame at the canvas's top-left, zeros and mask elsewhere."""
        img = torch.zeros(1, 3, a.height, a.width, device=device)
        img[:, :, :frame_h, :frame_w] = (torch.rand(1, 3, frame_h, frame_w, device=device) - mean) / std
        mask = torch.ones(1, a.height, a.width, dtype=torch.bool, device=device)
        mask[:, :frame_h, :frame_w] = False
        return img.float(), mask

    # A 4:3 frame at upstream's size (1066x800 on the default canvas) for the trace.
    frame_h = min(a.height, 800)
    img, img_mask = on_canvas(min(a.width, frame_h * 4 // 3), frame_h)
    inputs = (img, img_mask, input_ids, attn, pos, types, tmask)

    with torch.no_grad():
        eager_logits, eager_boxes = wrapper(*inputs)
        traced = torch.jit.trace(wrapper, inputs, check_trace=False)
        # Check on a different image with another frame extent (16:9): constants baked from the
        # first image or its mask would show up here.
        img2, mask2 = on_canvas(a.width, min(a.height, a.width * 9 // 16))
        e_l, e_b = wrapper(img2, mask2, *inputs[2:])
        t_l, t_b = traced(img2, mask2, *inputs[2:])
    finite = torch.isfinite(e_l)
    err_l = (e_l[finite] - t_l[finite]).abs().max().item()
    err_b = (e_b - t_b).abs().max().item()
    print(f"logits {tuple(eager_logits.shape)} boxes {tuple(eager_boxes.shape)}; traced vs eager max |diff| "
          f"logits {err_l:.2e} boxes {err_b:.2e}")
    if tuple(eager_logits.shape) != (1, 900, 256) or tuple(eager_boxes.shape) != (1, 900, 4):
        sys.exit("unexpected output shapes; grasp-host expects logits [1,900,256] and boxes [1,900,4]")
    if err_l > 1e-2 or err_b > 1e-3:
        sys.exit("the traced model disagrees with the eager one; do not use it")

    model_path = os.path.join(a.out_dir, "groundingdino.pt")
    traced.save(model_path)
    saved = model.tokenizer.save_vocabulary(a.out_dir)
    vocab_path = os.path.join(a.out_dir, "vocab.txt")
    if not os.path.exists(vocab_path):
        src = next((p for p in saved if p.endswith(".txt")), None)
        if src is None:
            sys.exit("the tokenizer did not write vocab.txt; copy bert-base-uncased's vocab.txt here by hand")
        shutil.copy(src, vocab_path)
    with open(os.path.join(a.out_dir, "gdino.json"), "w") as f:
        json.dump({"gdino": {"model": model_path, "vocab": vocab_path, "device": a.device,
                             "input_width": a.width, "input_height": a.height,
                             "resize_short_side": 800, "resize_max_side": 1333, "text_length": a.text_length,
                             "box_threshold": 0.35, "text_threshold": 0.25}}, f, indent=2)
    print(f"wrote {model_path}, {vocab_path} and gdino.json")
    if a.triton_repo:
        write_triton_repo(a.triton_repo, a.model_name, model_path, a.width, a.height, a.text_length, a.max_batch_size)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Writes a tiny TorchScript stand-in for GroundingDINO plus vocab files, for the C++ tests.

Run by the test build with Debian's /usr/bin/python3 (python3-torch):
    /usr/bin/python3 make_tiny_gdino.py --out-dir DIR

The model has exactly the exported GroundingDINO signature, with a batch dimension B
    forward(img, img_mask, input_ids, attention_mask, position_ids, token_type_ids, text_token_mask)
      -> (logits [B,900,256], boxes [B,900,4])
and each batch entry b's outputs are a deterministic function of entry b's inputs only, so the
C++ side can be checked exactly (tokenization, masks, position ids, thresholds, label mapping,
image normalization, and that a batch answers each entry as if it ran alone):
  * query slot k < L "looks at" token k. Its logit for token t is level[input_ids[b, t]] when
    text_token_mask[b, k, t] and attention_mask[b, t], else -20. level[] is a per-token table
    (see LEVELS): a wrong mask, wrong ids or unmasked padding change which tokens light up.
  * box of slot k: cx = 0.05 + 0.1 * position_ids[b, k] + 0.3 * token_type_ids[b, k]
                        (position ids must restart per phrase; type ids zero)
                   cy = vh / (vh + vw)   (vh x vw: the unpadded region of img_mask[b], i.e. the
                        resized frame; the canvas is img's H x W)
                   w  = sigmoid(img[b, 2, 0, 0])   (blue of the top-left pixel, normalized)
                   h  = sigmoid(img[b, 0, 0, 0])   (red of the top-left pixel, normalized)
  * it raises on wrong dtypes or ranks, like a traced model would fail on them, and when a
    padded pixel (img_mask true) of img is not zero, or the frame is not at the top-left.
Also written: the same model fixed to B = 1 (an export without a batch dimension), models with
a wrong signature and a vocab without [CLS].
"""
import argparse
import math
import os

import torch

# TorchScript cannot close over globals, so the forwards spell out 900 queries x 256 tokens.


def logit(p):
    return math.log(p / (1.0 - p))


# Probability each token lights up with, when it is visible to the slot.
LEVELS = {
    ".": 0.5,
    "bright": 0.9,
    "dim": 0.3,
    "faint": 0.2,
}
DEFAULT_LEVEL = 0.05  # words not listed (nouns, colours) barely light up
SPECIAL_LEVEL = 0.01  # [CLS], [SEP], [PAD], [UNK]

WORDS = ["bright", "dim", "faint", "red", "blue", "green", "pink", "yellow", "cube", "ball",
         "bottle", "objects", "things", "metal", "object", "un", "##aff", "##able", "##s"]


def vocab_lines():
    # BERT-uncased layout for the ids that matter: [PAD]=0 [UNK]=100 [CLS]=101 [SEP]=102
    # [MASK]=103 "."=1012 "?"=1029.
    lines = ["[PAD]"] + [f"[unused{i}]" for i in range(99)] + ["[UNK]", "[CLS]", "[SEP]", "[MASK]"]
    lines += WORDS
    while len(lines) < 1012:
        lines.append(f"[unused{len(lines)}]")
    lines.append(".")
    while len(lines) < 1029:
        lines.append(f"[unused{len(lines)}]")
    lines.append("?")
    return lines


def level_table(lines):
    lv = torch.full((len(lines),), logit(DEFAULT_LEVEL), dtype=torch.float32)
    for i, tok in enumerate(lines):
        if tok.startswith("[") and tok.endswith("]"):
            lv[i] = logit(SPECIAL_LEVEL)
        elif tok in LEVELS:
            lv[i] = logit(LEVELS[tok])
    return lv


def check_inputs(img: torch.Tensor, img_mask: torch.Tensor, input_ids: torch.Tensor, attention_mask: torch.Tensor,
                 position_ids: torch.Tensor, token_type_ids: torch.Tensor, text_token_mask: torch.Tensor,
                 batch_one_only: bool):
    if img.dtype != torch.float32 or img.dim() != 4 or img.size(1) != 3:
        raise RuntimeError("img must be float32 [B,3,H,W]")
    B = img.size(0)
    if batch_one_only and B != 1:
        raise RuntimeError("img must be float32 [1,3,H,W]")
    if img_mask.dtype != torch.bool or img_mask.dim() != 3 or img_mask.size(0) != B or \
            img_mask.size(1) != img.size(2) or img_mask.size(2) != img.size(3):
        raise RuntimeError("img_mask must be bool [B,H,W]")
    if bool((img.abs().sum(1) * img_mask.to(torch.float32)).sum() > 0.0):
        raise RuntimeError("padded pixels of img must be zero")
    if bool(img_mask[:, 0, 0].any()):
        raise RuntimeError("the frame must start at the canvas's top-left")
    if input_ids.dtype != torch.int64 or position_ids.dtype != torch.int64 or token_type_ids.dtype != torch.int64:
        raise RuntimeError("input_ids, position_ids, token_type_ids must be int64")
    if attention_mask.dtype != torch.bool or text_token_mask.dtype != torch.bool:
        raise RuntimeError("attention_mask and text_token_mask must be bool")
    L = input_ids.size(1)
    if input_ids.dim() != 2 or input_ids.size(0) != B or attention_mask.size(0) != B or \
            attention_mask.size(1) != L or position_ids.size(0) != B or position_ids.size(1) != L or \
            token_type_ids.size(0) != B or token_type_ids.size(1) != L:
        raise RuntimeError("text inputs must be [B,L]")
    if text_token_mask.dim() != 3 or text_token_mask.size(0) != B or text_token_mask.size(1) != L or \
            text_token_mask.size(2) != L:
        raise RuntimeError("text_token_mask must be [B,L,L]")
    if L > 256:
        raise RuntimeError("L > 256")


class TinyGdino(torch.nn.Module):
    batch_one_only: bool

    def __init__(self, level, batch_one_only: bool):
        super().__init__()
        self.register_buffer("level", level)
        self.batch_one_only = batch_one_only

    def forward(self, img: torch.Tensor, img_mask: torch.Tensor, input_ids: torch.Tensor,
                attention_mask: torch.Tensor, position_ids: torch.Tensor, token_type_ids: torch.Tensor,
                text_token_mask: torch.Tensor):
        check_inputs(img, img_mask, input_ids, attention_mask, position_ids, token_type_ids, text_token_mask,
                     self.batch_one_only)
        B = img.size(0)
        L = input_ids.size(1)
        logits = torch.full([B, 900, 256], -20.0)
        boxes = torch.zeros([B, 900, 4])
        for b in range(B):
            lev = self.level[input_ids[b]]                                     # [L]
            visible = text_token_mask[b] & attention_mask[b].unsqueeze(0)      # [k, t]
            raw = torch.where(visible, lev.unsqueeze(0).expand(L, L), torch.full([L, L], -20.0))
            raw = torch.where(attention_mask[b].unsqueeze(1), raw, torch.full([L, L], -20.0))  # padded slots
            logits[b, :L, :L] = raw
            valid = ~img_mask[b]
            vh = valid.any(1).to(torch.float32).sum()
            vw = valid.any(0).to(torch.float32).sum()
            boxes[b, :L, 0] = 0.05 + 0.1 * position_ids[b].to(torch.float32) + \
                0.3 * token_type_ids[b].to(torch.float32)
            boxes[b, :L, 1] = vh / (vh + vw)
            boxes[b, :L, 2] = torch.sigmoid(img[b, 2, 0, 0])
            boxes[b, :L, 3] = torch.sigmoid(img[b, 0, 0, 0])
        return logits, boxes


class MissingInput(torch.nn.Module):
    """The export before the padded canvas: no img_mask."""

    def forward(self, img: torch.Tensor, input_ids: torch.Tensor, attention_mask: torch.Tensor,
                position_ids: torch.Tensor, token_type_ids: torch.Tensor, text_token_mask: torch.Tensor):
        return torch.zeros([1, 900, 256]), torch.zeros([1, 900, 4])


class WrongOutputs(torch.nn.Module):
    def forward(self, img: torch.Tensor, img_mask: torch.Tensor, input_ids: torch.Tensor,
                attention_mask: torch.Tensor, position_ids: torch.Tensor, token_type_ids: torch.Tensor,
                text_token_mask: torch.Tensor):
        return torch.zeros([1, 900, 256]), torch.zeros([1, 900, 3])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    lines = vocab_lines()
    with open(os.path.join(args.out_dir, "vocab.txt"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out_dir, "vocab_no_cls.txt"), "w", encoding="utf-8") as f:
        f.write("\n".join(t if t != "[CLS]" else "[unused_cls]" for t in lines) + "\n")
    torch.jit.script(TinyGdino(level_table(lines), False)).save(os.path.join(args.out_dir, "tiny_gdino.pt"))
    torch.jit.script(TinyGdino(level_table(lines), True)).save(os.path.join(args.out_dir, "tiny_gdino_batch1.pt"))
    torch.jit.script(MissingInput()).save(os.path.join(args.out_dir, "tiny_gdino_missing_input.pt"))
    torch.jit.script(WrongOutputs()).save(os.path.join(args.out_dir, "tiny_gdino_wrong_outputs.pt"))


if __name__ == "__main__":
    main()

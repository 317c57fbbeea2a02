#!/usr/bin/python3
"""Checks grasp's C++ GroundingDINO pre-processing against upstream's own code.

Run by perception_gdino_upstream_test (gdino_upstream_test.cpp) with Debian's /usr/bin/python3
(python3-torch):  upstream_gdino_check.py CASES.json
CASES.json holds what the C++ built: per caption the input_ids, text_token_mask and position_ids
(encode_caption), per image size the resized size (gdino_resize_size). This script recomputes
them with VERBATIM copies of upstream's functions (below) and exits 1 on any difference.

The two functions are copied unchanged from IDEA-Research/GroundingDINO at commit 856dde2
(Apache License 2.0; bertwarper.py: Copyright (c) 2023 IDEA; transforms.py: Copyright (c)
Facebook, Inc. and its affiliates): groundingdino/models/GroundingDINO/bertwarper.py
generate_masks_with_special_tokens_and_transfer_map, and the get_size_with_aspect_ratio
closure of resize() in groundingdino/datasets/transforms.py (un-nested). Upstream's tokenizer
(transformers' BertTokenizerFast) is not available here, so the token ids themselves come
from the C++ WordPiece tokenizer; what is compared is everything built from them.
"""
import json
import sys

import torch


# ---- verbatim: groundingdino/models/GroundingDINO/bertwarper.py (856dde2) ----
def generate_masks_with_special_tokens_and_transfer_map(tokenized, special_tokens_list, tokenizer):
    """Generate attention mask between each pair of special tokens
    Args:
        input_ids (torch.Tensor): input ids. Shape: [bs, num_token]
        special_tokens_mask (list): special tokens mask.
    Returns:
        torch.Tensor: attention mask between each special tokens.
    """
    input_ids = tokenized["input_ids"]
    bs, num_token = input_ids.shape
    # special_tokens_mask: bs, num_token. 1 for special tokens. 0 for normal tokens
    special_tokens_mask = torch.zeros((bs, num_token), device=input_ids.device).bool()
    for special_token in special_tokens_list:
        special_tokens_mask |= input_ids == special_token

    # idxs: each row is a list of indices of special tokens
    idxs = torch.nonzero(special_tokens_mask)

    # generate attention mask and positional ids
    attention_mask = (
        torch.eye(num_token, device=input_ids.device).bool().unsqueeze(0).repeat(bs, 1, 1)
    )
    position_ids = torch.zeros((bs, num_token), device=input_ids.device)
    cate_to_token_mask_list = [[] for _ in range(bs)]
    previous_col = 0
    for i in range(idxs.shape[0]):
        row, col = idxs[i]
        if (col == 0) or (col == num_token - 1):
            attention_mask[row, col, col] = True
            position_ids[row, col] = 0
        else:
            attention_mask[row, previous_col + 1 : col + 1, previous_col + 1 : col + 1] = True
            position_ids[row, previous_col + 1 : col + 1] = torch.arange(
                0, col - previous_col, device=input_ids.device
            )
            c2t_maski = torch.zeros((num_token), device=input_ids.device).bool()
            c2t_maski[previous_col + 1 : col] = True
            cate_to_token_mask_list[row].append(c2t_maski)
        previous_col = col

    cate_to_token_mask_list = [
        torch.stack(cate_to_token_mask_listi, dim=0)
        for cate_to_token_mask_listi in cate_to_token_mask_list
    ]

    # # padding mask
    # padding_mask = tokenized['attention_mask']
    # attention_mask = attention_mask & padding_mask.unsqueeze(1).bool() & padding_mask.unsqueeze(2).bool()

    return attention_mask, position_ids.to(torch.long), cate_to_token_mask_list


# ---- verbatim: groundingdino/datasets/transforms.py resize() (856dde2), its closure un-nested ----
def get_size_with_aspect_ratio(image_size, size, max_size=None):
    w, h = image_size
    if max_size is not None:
        min_original_size = float(min((w, h)))
        max_original_size = float(max((w, h)))
        if max_original_size / min_original_size * size > max_size:
            size = int(round(max_size * min_original_size / max_original_size))

    if (w <= h and w == size) or (h <= w and h == size):
        return (h, w)

    if w < h:
        ow = size
        oh = int(size * h / w)
    else:
        oh = size
        ow = int(size * w / h)

    return (oh, ow)


# ---- the comparison ----
def main():
    with open(sys.argv[1], encoding="utf-8") as f:
        cases = json.load(f)
    special = cases["special"]
    bad = []
    for i, c in enumerate(cases["captions"]):
        ids = torch.tensor([c["input_ids"]], dtype=torch.long)
        mask, pos, _ = generate_masks_with_special_tokens_and_transfer_map({"input_ids": ids}, special, None)
        want_mask = torch.tensor([c["text_token_mask"]], dtype=torch.bool)
        want_pos = torch.tensor([c["position_ids"]], dtype=torch.long)
        if not torch.equal(mask, want_mask):
            bad.append(f"caption {i} ({c['caption']!r}): text_token_mask differs: upstream {mask.int().tolist()}")
        if not torch.equal(pos, want_pos):
            bad.append(f"caption {i} ({c['caption']!r}): position_ids upstream {pos.tolist()}, "
                       f"grasp {want_pos.tolist()}")
    for s in cases["sizes"]:
        oh, ow = get_size_with_aspect_ratio((s["w"], s["h"]), s["short"], s["max"])
        if (ow, oh) != (s["out_w"], s["out_h"]):
            bad.append(f"resize {s['w']}x{s['h']} (short {s['short']}, max {s['max']}): upstream {ow}x{oh}, "
                       f"grasp {s['out_w']}x{s['out_h']}")
    for b in bad:
        print(b)
    print(f"{len(cases['captions'])} captions, {len(cases['sizes'])} sizes compared, {len(bad)} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Every config key the daemons print is documented in docs/CONFIG.md, and every documented key exists.

Usage: config_doc_check.py CONFIG.md --fw EFFECTIVE.json... --host EFFECTIVE.json...
                            [--fw-defaults DEFAULTS.json] [--host-defaults DEFAULTS.json]

The EFFECTIVE files are what `grasp-fw check-config` and `grasp-host check-config` printed.
They are flattened to dotted keys: objects join with ".", an array of objects becomes "key[]"
followed by its elements' keys (the union over the elements), and any other array or value is
a leaf ("servo.gpiod.lines", "control.fsm.search_stations").

docs/CONFIG.md is read by its level-2 headings: one naming `firmware.json` holds grasp-fw's keys,
one naming `host.json` grasp-host's. In those, a key table is a table whose header's first cell
is "key"; the first cell of each row names one or more full dotted keys in backticks.
`<camera>` and `<joint>` in a documented key stand for each camera and each joint.

Both directions are checked: a printed key without a row (forward), and a row whose key the
daemon no longer prints (reverse). With --*-defaults (check-config's output for an empty
config), a row whose "default" cell is exactly one JSON value in backticks must match the
printed default (rows of array elements, `key[]...`, are skipped: the default list is not made of
default elements). Exit 0 when all hold, 1 with one line per problem.
"""

import argparse
import json
import re
import sys

PLACEHOLDERS = {
    "<camera>": ["effector", "shelf"],
    "<joint>": ["yaw_deg", "pitch_deg", "roll_deg", "gantry_x_m", "gantry_y_m", "gantry_z_m", "claw"],
}

# Printed keys that are not config keys, and config keys that are never printed, with why.
NOT_KEYS = {
    "host": {"link.psk": "check-config prints the key's length, not the key (set by link.psk_hex / link.psk_file)"},
}
NEVER_PRINTED = {
    "fw": {"link.psk_hex": "a secret", "link.psk_file": "resolved into the key, which is never printed"},
    "host": {"link.psk_hex": "a secret", "link.psk_file": "resolved into the key, which is never printed"},
}


def flatten(prefix, value, out):
    """Adds {dotted key: value} to `out` (the first element's value for `key[]...`)."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, list) and value and all(isinstance(e, dict) for e in value):
        for e in value:
            flatten(prefix + "[]", e, out)
    else:
        out.setdefault(prefix, value)


def expand(key):
    for ph, names in PLACEHOLDERS.items():
        if ph in key:
            return [k for n in names for k in expand(key.replace(ph, n))]
    return [key]


def documented_keys(path):
    """{"fw": {key: (line, default cell)}, "host": ...} from the key tables of CONFIG.md."""
    docs = {"fw": {}, "host": {}}
    which = None
    in_key_table = False
    default_col = None
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            if line.startswith("## "):
                which = "fw" if "firmware.json" in line else "host" if "host.json" in line else None
                in_key_table = False
                continue
            if not line.startswith("|"):
                in_key_table = False
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells[0].lower() == "key":
                in_key_table = True
                lower = [c.lower() for c in cells]
                default_col = lower.index("default") if "default" in lower else None
                continue
            if not in_key_table or which is None or set(cells[0]) <= set("-: "):
                continue
            names = re.findall(r"`([^`]+)`", cells[0])
            if not names:
                print(f"{path}:{lineno}: a key table row without a `key`: {line.strip()}")
                docs[which]["\0bad"] = (lineno, "")
            default = cells[default_col] if default_col is not None and default_col < len(cells) else ""
            for name in names:
                for k in expand(name):
                    docs[which][k] = (lineno, default)
    return docs


CHECKED_DEFAULTS = []


def check_default(key, cell, printed):
    """A problem message, or None. Only a cell that is exactly one `JSON value` is checked."""
    m = re.fullmatch(r"`([^`]+)`", cell)
    if m is None or "[]" in key or key not in printed:
        return None
    CHECKED_DEFAULTS.append(key)
    try:
        documented = json.loads(m.group(1))
    except json.JSONDecodeError:
        return f"key `{key}`: default cell {cell} is not a JSON value"
    if documented != printed[key] or isinstance(documented, bool) != isinstance(printed[key], bool):
        return f"key `{key}`: documented default {m.group(1)}, check-config prints {json.dumps(printed[key])}"
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("config_md")
    ap.add_argument("--fw", nargs="+", default=[])
    ap.add_argument("--host", nargs="+", default=[])
    ap.add_argument("--fw-defaults")
    ap.add_argument("--host-defaults")
    a = ap.parse_args()

    printed = {"fw": {}, "host": {}}
    for which, files in (("fw", a.fw), ("host", a.host)):
        for p in files:
            with open(p, encoding="utf-8") as f:
                flatten("", json.load(f), printed[which])
        for k in NOT_KEYS.get(which, {}):
            printed[which].pop(k, None)
    defaults = {"fw": {}, "host": {}}
    for which, p in (("fw", a.fw_defaults), ("host", a.host_defaults)):
        if p:
            with open(p, encoding="utf-8") as f:
                flatten("", json.load(f), defaults[which])

    docs = documented_keys(a.config_md)
    names = {"fw": "grasp-fw (firmware.json)", "host": "grasp-host (host.json)"}
    problems = 0
    for which in ("fw", "host"):
        documented = docs[which]
        if "\0bad" in documented:
            problems += 1
            del documented["\0bad"]
        for k in sorted(set(printed[which]) - set(documented)):
            print(f"{a.config_md}: {names[which]} key `{k}` is not documented (add a row to its section's table)")
            problems += 1
        for k in sorted(set(documented) - set(printed[which]) - set(NEVER_PRINTED.get(which, {}))):
            print(f"{a.config_md}:{documented[k][0]}: {names[which]} key `{k}` is documented but "
                  f"check-config does not print it (a stale row, or a misspelt key)")
            problems += 1
        for k in sorted(documented):
            line, cell = documented[k]
            if (msg := check_default(k, cell, defaults[which])) is not None:
                print(f"{a.config_md}:{line}: {names[which]} {msg}")
                problems += 1
    if problems:
        print(f"{problems} problem(s)")
        return 1
    print(f"ok: {len(printed['fw'])} grasp-fw keys and {len(printed['host'])} grasp-host keys documented, "
          f"{len(CHECKED_DEFAULTS)} documented defaults match")
    return 0


if __name__ == "__main__":
    sys.exit(main())

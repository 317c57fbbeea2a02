#!/usr/bin/python3
"""A small KServe v2 (Open Inference Protocol) server: the simulated twin of Triton for the tests.

    /usr/bin/python3 kserve_twin.py --model-repository REPO --port-file F [--port 0] [--token T]
                                    [--tls-cert CERT.pem --tls-key KEY.pem]   (https)

It serves a Triton model repository as tools/export_groundingdino.py writes it
(REPO/<model>/config.pbtxt + REPO/<model>/1/model.pt, platform pytorch_libtorch) by running the
TorchScript file with python3-torch, and follows the published protocol, binary tensor extension
included:
    GET  /v2/health/live, /v2/health/ready
    GET  /v2/models/<m>[/versions/<v>]/ready
    GET  /v2/models/<m>[/versions/<v>]           metadata (a leading -1 when max_batch_size > 0)
    POST /v2/models/<m>[/versions/<v>]/infer     JSON, or JSON header + binary tensors
It checks what the protocol requires of a client and answers 400 when a client breaks it: the
Inference-Header-Content-Length header on a binary body, each input's name, datatype and shape
against config.pbtxt, parameters.binary_data_size equal to the tensor's byte size, and the binary
bytes adding up to the body. Outputs come back binary when asked (parameters.binary_data), else as
JSON "data". A batch larger than 1 is run one entry at a time and concatenated, as Triton's
batcher would hand the model a batch.

Test hooks (not part of the protocol; never authenticated):
    POST /twin/control {"fail_503": N, "delay_ms": D, "health_ready": bool, "model_ready": bool,
                        "malformed": bool, "wrong_output_shape": bool, "json_outputs": bool,
                        "metadata_img_channels": C}   -- any subset; "reset": true restores defaults
    GET  /twin/stats   {"infer_requests", "concurrent", "max_concurrent", "last_authorization", "rejections"}
Triton itself does not install on the GRASP build machine; this server stands in for it.
"""
import argparse
import json
import os
import re
import ssl
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import torch

DTYPES = {
    "TYPE_FP32": ("FP32", torch.float32, 4),
    "TYPE_INT64": ("INT64", torch.int64, 8),
    "TYPE_INT32": ("INT32", torch.int32, 4),
    "TYPE_BOOL": ("BOOL", torch.bool, 1),
    "TYPE_UINT8": ("UINT8", torch.uint8, 1),
}
BY_V2 = {v[0]: v for v in DTYPES.values()}


def parse_pbtxt(text):
    """The protobuf text format subset config.pbtxt uses: key: value, key [ ... ], key { ... }."""
    tokens = re.findall(r'"(?:[^"\\]|\\.)*"|[{}\[\]:,]|[^\s{}\[\]:,"]+', re.sub(r"#.*", "", text))
    pos = 0

    def value():
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if tok == "{":
            return message("}")
        if tok == "[":
            items = []
            while tokens[pos] != "]":
                if tokens[pos] == ",":
                    pos += 1
                    continue
                items.append(value())
            pos += 1
            return items
        if tok.startswith('"'):
            return json.loads(tok)
        try:
            return int(tok)
        except ValueError:
            return tok

    def message(end):
        nonlocal pos
        out = {}
        while pos < len(tokens) and tokens[pos] != end:
            key = tokens[pos]
            pos += 1
            if tokens[pos] == ":":
                pos += 1
            out[key] = value()
        pos += 1
        return out

    return message(None)


class Model:
    def __init__(self, directory):
        with open(os.path.join(directory, "config.pbtxt"), encoding="utf-8") as f:
            self.config = parse_pbtxt(f.read())
        self.name = self.config.get("name", os.path.basename(directory))
        if self.config.get("platform") != "pytorch_libtorch":
            raise SystemExit(f"{directory}: platform is not pytorch_libtorch")
        self.max_batch = int(self.config.get("max_batch_size", 0))
        self.inputs = self.config.get("input", [])
        self.outputs = self.config.get("output", [])
        versions = sorted(d for d in os.listdir(directory) if d.isdigit())
        if not versions:
            raise SystemExit(f"{directory}: no version directory")
        self.versions = versions
        self.module = torch.jit.load(os.path.join(directory, versions[-1], "model.pt"))
        self.module.eval()
        self.lock = threading.Lock()

    def declared_shape(self, t):
        dims = [int(d) for d in t["dims"]]
        return [-1] + dims if self.max_batch > 0 else dims

    def metadata(self, state):
        def entry(t, override=None):
            shape = self.declared_shape(t)
            if override is not None:
                shape = list(shape)
                shape[-3] = override
            return {"name": t["name"], "datatype": DTYPES[t["data_type"]][0], "shape": shape}
        channels = state.get("metadata_img_channels")
        return {
            "name": self.name,
            "versions": self.versions,
            "platform": "pytorch_libtorch",
            "inputs": [entry(t, channels if t["name"] == "img" and channels else None) for t in self.inputs],
            "outputs": [entry(t) for t in self.outputs],
        }


class Twin:
    def __init__(self, repo, token):
        self.models = {}
        for d in sorted(os.listdir(repo)):
            if os.path.isfile(os.path.join(repo, d, "config.pbtxt")):
                m = Model(os.path.join(repo, d))
                self.models[m.name] = m
        self.token = token
        self.lock = threading.Lock()
        self.reset()

    def reset(self):
        self.state = {"fail_503": 0, "delay_ms": 0, "health_ready": True, "model_ready": True, "malformed": False,
                      "wrong_output_shape": False, "json_outputs": False, "metadata_img_channels": None}
        # The requests being served now stay counted: a test's reset must not forget a slow one.
        self.concurrent = getattr(self, "concurrent", 0)
        self.stats = {"infer_requests": 0, "max_concurrent": self.concurrent, "last_authorization": None,
                      "rejections": []}


class ProtocolError(Exception):
    pass


def check_and_decode(model, header, binary):
    """The inputs as tensors, after every check the protocol asks of a client."""
    declared = {t["name"]: t for t in model.inputs}
    tensors = {}
    offset = 0
    for inp in header.get("inputs", []):
        name = inp.get("name")
        if name not in declared:
            raise ProtocolError(f"unknown input {name!r}")
        t = declared[name]
        v2, dtype, size = DTYPES[t["data_type"]]
        if inp.get("datatype") != v2:
            raise ProtocolError(f"input {name}: datatype {inp.get('datatype')} but the model takes {v2}")
        shape = inp.get("shape")
        want = model.declared_shape(t)
        if not isinstance(shape, list) or len(shape) != len(want) or any(
                w >= 0 and s != w for s, w in zip(shape, want)):
            raise ProtocolError(f"input {name}: shape {shape} does not match {want}")
        if model.max_batch > 0 and shape[0] > model.max_batch:
            raise ProtocolError(f"input {name}: batch {shape[0]} exceeds max_batch_size {model.max_batch}")
        count = 1
        for s in shape:
            count *= s
        params = inp.get("parameters", {})
        if "binary_data_size" in params:
            n = params["binary_data_size"]
            if n != count * size:
                raise ProtocolError(f"input {name}: binary_data_size {n} but {v2} {shape} is {count * size} bytes")
            if offset + n > len(binary):
                raise ProtocolError(f"input {name}: the body ends before its {n} bytes")
            raw = bytearray(binary[offset:offset + n])
            offset += n
            tensors[name] = torch.frombuffer(raw, dtype=torch.uint8 if dtype == torch.bool else dtype).reshape(
                shape).to(dtype) if n else torch.zeros(shape, dtype=dtype)
        elif "data" in inp:
            tensors[name] = torch.tensor(inp["data"], dtype=dtype).reshape(shape)
        else:
            raise ProtocolError(f"input {name}: neither binary_data_size nor data")
    if offset != len(binary):
        raise ProtocolError(f"{len(binary) - offset} bytes after the last binary input")
    missing = [n for n in declared if n not in tensors]
    if missing:
        raise ProtocolError(f"missing inputs {missing}")
    return tensors


def run_model(model, tensors, state):
    names = [t["name"] for t in model.inputs]
    batch = tensors[names[0]].shape[0] if model.max_batch > 0 else 1
    per_output = [[] for _ in model.outputs]
    with model.lock, torch.no_grad():
        for b in range(batch):
            args = [tensors[n][b:b + 1] if model.max_batch > 0 else tensors[n] for n in names]
            outs = model.module(*args)
            outs = list(outs.values()) if isinstance(outs, dict) else list(outs)
            for i, t in enumerate(model.outputs):
                index = int(t["name"].rsplit("__", 1)[1]) if "__" in t["name"] else i
                per_output[i].append(outs[index])
    results = [torch.cat(p, 0) if model.max_batch > 0 else p[0] for p in per_output]
    if state["wrong_output_shape"]:
        results = [r[..., :3] if r.shape[-1] == 4 else r for r in results]
    return results


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    twin = None

    def log_message(self, fmt, *args):  # quiet: the test log holds only what matters
        pass

    def leave(self):
        """Stops counting this infer request as in flight: before its reply is written, since the
        client may send its next request as soon as it has read the reply."""
        if getattr(self, "in_flight", False):
            self.in_flight = False
            with self.twin.lock:
                self.twin.concurrent -= 1

    def reply(self, status, body=b"", content_type="application/json", extra=None):
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
        self.leave()
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        self.wfile.write(body)

    def reject(self, status, message):
        with self.twin.lock:
            self.twin.stats["rejections"].append(message)
        self.reply(status, {"error": message})

    def authorized(self):
        auth = self.headers.get("Authorization")
        with self.twin.lock:
            self.twin.stats["last_authorization"] = auth
        if self.twin.token and auth != "Bearer " + self.twin.token:
            self.reply(401, {"error": "unauthorized"})
            return False
        return True

    def model_of(self, path):
        m = re.fullmatch(r"/v2/models/([^/]+)(?:/versions/([^/]+))?(/ready|/infer)?", path)
        if not m:
            return None, None, None
        model = self.twin.models.get(m.group(1))
        if model is None or (m.group(2) and m.group(2) not in model.versions):
            return "missing", m.group(1), m.group(3)
        return model, m.group(1), m.group(3)

    def do_GET(self):
        if self.path == "/twin/stats":
            with self.twin.lock:
                return self.reply(200, dict(self.twin.stats, concurrent=self.twin.concurrent))
        if not self.authorized():
            return None
        state = self.twin.state
        if self.path == "/v2/health/live":
            return self.reply(200)
        if self.path == "/v2/health/ready":
            return self.reply(200 if state["health_ready"] else 503)
        model, name, tail = self.model_of(self.path)
        if model is None or tail == "/infer":
            return self.reply(404, {"error": "not found"})
        if model == "missing":
            return self.reply(404, {"error": f"unknown model {name}"})
        if tail == "/ready":
            return self.reply(200 if state["model_ready"] else 400)
        return self.reply(200, model.metadata(state))

    def do_POST(self):
        length = int(self.headers.get("Content-Length", "0"))
        body = self.rfile.read(length)
        if self.path == "/twin/control":
            update = json.loads(body or b"{}")
            with self.twin.lock:
                if update.pop("reset", False):
                    self.twin.reset()
                self.twin.state.update(update)
            return self.reply(200, self.twin.state)
        if not self.authorized():
            return None
        model, name, tail = self.model_of(self.path)
        if model in (None, "missing") or tail != "/infer":
            return self.reply(404, {"error": f"no model {name}"})
        with self.twin.lock:
            self.twin.stats["infer_requests"] += 1
            self.twin.concurrent += 1
            self.twin.stats["max_concurrent"] = max(self.twin.stats["max_concurrent"], self.twin.concurrent)
            self.in_flight = True
            state = dict(self.twin.state)
            busy = state["fail_503"] > 0
            if busy:
                self.twin.state["fail_503"] -= 1
        try:
            if state["delay_ms"]:
                time.sleep(state["delay_ms"] / 1000.0)
            if busy:
                return self.reply(503, {"error": "busy"})
            return self.infer(model, body, state)
        finally:
            self.leave()

    def infer(self, model, body, state):
        hlen = self.headers.get("Inference-Header-Content-Length")
        try:
            if hlen is None:
                try:
                    header = json.loads(body)
                except ValueError:
                    raise ProtocolError("a binary body without Inference-Header-Content-Length")
                binary = b""
            else:
                hlen = int(hlen)
                if hlen > len(body):
                    raise ProtocolError("Inference-Header-Content-Length exceeds the body")
                header = json.loads(body[:hlen])
                binary = body[hlen:]
            tensors = check_and_decode(model, header, binary)
        except (ProtocolError, ValueError) as e:
            return self.reject(400, str(e))
        results = run_model(model, tensors, state)
        if state["malformed"]:
            return self.reply(200, b'{"outputs": [ {"name": ', extra={"Inference-Header-Content-Length": "20"})
        asked = {o["name"]: o.get("parameters", {}).get("binary_data", False) for o in header.get("outputs", [])}
        out_header = {"model_name": model.name, "model_version": model.versions[-1], "id": header.get("id", ""),
                      "outputs": []}
        blobs = []
        for t, r in zip(model.outputs, results):
            if asked and t["name"] not in asked:
                continue
            entry = {"name": t["name"], "datatype": DTYPES[t["data_type"]][0], "shape": list(r.shape)}
            if asked.get(t["name"]) and not state["json_outputs"]:
                raw = r.contiguous().numpy().tobytes() if r.dtype != torch.bool else r.to(torch.uint8).numpy().tobytes()
                entry["parameters"] = {"binary_data_size": len(raw)}
                blobs.append(raw)
            else:
                entry["data"] = r.flatten().tolist()
            out_header["outputs"].append(entry)
        head = json.dumps(out_header).encode()
        if not blobs:
            return self.reply(200, head)
        return self.reply(200, head + b"".join(blobs), "application/octet-stream",
                          {"Inference-Header-Content-Length": str(len(head))})


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model-repository", required=True)
    ap.add_argument("--port", type=int, default=0)
    ap.add_argument("--port-file", required=True)
    ap.add_argument("--token", default="")
    ap.add_argument("--tls-cert", help="serve https with this certificate (PEM)")
    ap.add_argument("--tls-key", help="the certificate's private key (PEM)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    Handler.twin = Twin(args.model_repository, args.token)
    server = ThreadingHTTPServer(("127.0.0.1", args.port), Handler)
    server.daemon_threads = True
    if args.tls_cert:
        ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
        ctx.load_cert_chain(args.tls_cert, args.tls_key)
        server.socket = ctx.wrap_socket(server.socket, server_side=True)
    tmp = args.port_file + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(f"{server.server_address[1]}\n")
    os.replace(tmp, args.port_file)
    print(f"kserve twin ({'https' if args.tls_cert else 'http'}) on 127.0.0.1:{server.server_address[1]} serving {sorted(Handler.twin.models)}", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())

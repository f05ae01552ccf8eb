"""Load test of the REST API: concurrent generate requests from this process over loopback.

    .venv/bin/python benchmarks/load_test.py                    # a fresh server, shipped model
    .venv/bin/python benchmarks/load_test.py --fake             # the tests' procedural stand-in
    .venv/bin/python benchmarks/load_test.py --checkpoint PT    # another model
    .venv/bin/python benchmarks/load_test.py --url http://127.0.0.1:5000 --server-pid PID

Unless ``--url`` is given, the server is started here as a separate process
(``python -m sketch2cloth.server.serve``, or ``tests/test_server.py`` for ``--fake``) on a free
port with a temporary store, so client and server are two processes on one machine. All
``--requests`` requests (default 50) are sent at once from ``--concurrency`` threads (default
all of them) and must come back 201.

Prints one JSON line: errors, status counts, latency p50 / p95 / max (seconds, from sending the
request to the last byte of the answer), wall time, throughput, and the server's peak resident
memory (VmHWM of its process, MiB). Exits 1 if any request failed.
"""

from __future__ import annotations

import argparse
import http.client
import json
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import uuid
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def start_server(command: list[str]) -> tuple[subprocess.Popen, str]:
    """Start a server that prints ``serving on URL`` first; returns the process and URL."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                               text=True, cwd=REPO)
    line = process.stdout.readline()
    if not line.startswith("serving on "):
        process.kill()
        raise SystemExit(f"the server did not start: {line!r}")
    return process, line.split()[-1]


def peak_memory_mib(pid: int) -> float:
    """Peak resident memory of a process (Linux /proc VmHWM), MiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmHWM for process {pid}")


def multipart_sketch(data: bytes, resolution: int) -> tuple[bytes, str]:
    """A generate request's body: the sketch file and the resolution field."""
    boundary = uuid.uuid4().hex
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"sketch\"; "
            f"filename=\"sketch.png\"\r\nContent-Type: image/png\r\n\r\n").encode() + data + (
        f"\r\n--{boundary}\r\nContent-Disposition: form-data; name=\"resolution\"\r\n\r\n"
        f"{resolution}\r\n--{boundary}--\r\n").encode()
    return body, f"multipart/form-data; boundary={boundary}"


def run_load(url: str, body: bytes, content_type: str, requests: int, concurrency: int,
             timeout: float) -> tuple[list[float], Counter, float]:
    """Send ``requests`` generate requests from ``concurrency`` threads, all released at once.

    Returns:
        latencies of the 201 answers (seconds), counts of outcomes (status codes, or the
        exception's name), and the wall time of the whole run.
    """
    parts = urllib.parse.urlsplit(url)
    latencies: list[float] = []
    outcomes: Counter = Counter()
    lock = threading.Lock()
    todo = iter(range(requests))
    barrier = threading.Barrier(concurrency + 1)

    def worker() -> None:
        barrier.wait()
        while True:
            with lock:
                if next(todo, None) is None:
                    return
            t = time.perf_counter()
            try:
                connection = http.client.HTTPConnection(parts.hostname, parts.port,
                                                        timeout=timeout)
                connection.request("POST", "/api/garments", body=body,
                                   headers={"Content-Type": content_type})
                response = connection.getresponse()
                data = response.read()
                connection.close()
                outcome = response.status
                if outcome == 201 and "id" not in json.loads(data):
                    outcome = "201 without id"
            except OSError as error:
                outcome = type(error).__name__
            elapsed = time.perf_counter() - t
            with lock:
                outcomes[outcome] += 1
                if outcome == 201:
                    latencies.append(elapsed)

    threads = [threading.Thread(target=worker) for _ in range(concurrency)]
    for thread in threads:
        thread.start()
    barrier.wait()
    start = time.perf_counter()
    for thread in threads:
        thread.join()
    return latencies, outcomes, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--url", help="a running server (no server is started)")
    which.add_argument("--fake", action="store_true",
                       help="serve the tests' procedural stand-in instead of a model")
    which.add_argument("--checkpoint", help="model checkpoint (default: the shipped model)")
    parser.add_argument("--server-pid", type=int, help="with --url: its process, for memory")
    parser.add_argument("--requests", type=int, default=50)
    parser.add_argument("--concurrency", type=int, help="client threads (default: --requests)")
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--sketch", type=Path, default=REPO / "examples" / "tshirt.png")
    parser.add_argument("--timeout", type=float, default=900.0, help="per request, seconds")
    args = parser.parse_args(argv)

    server, pid, url = None, args.server_pid, args.url
    store = tempfile.TemporaryDirectory(prefix="sketch2cloth-load-")
    if url is None:
        if args.fake:
            command = [sys.executable, str(REPO / "tests" / "test_server.py")]
        else:
            command = [sys.executable, "-m", "sketch2cloth.server.serve"]
            if args.checkpoint:
                command += ["--checkpoint", args.checkpoint]
        t = time.perf_counter()
        server, url = start_server([*command, "--port", "0", "--store", store.name])
        startup = time.perf_counter() - t
        pid = server.pid
    try:
        memory_before = peak_memory_mib(pid) if pid else None
        body, content_type = multipart_sketch(args.sketch.read_bytes(), args.resolution)
        latencies, outcomes, wall = run_load(url, body, content_type, args.requests,
                                             args.concurrency or args.requests, args.timeout)
        memory_peak = peak_memory_mib(pid) if pid else None
    finally:
        if server is not None:
            server.terminate()
            server.wait(30)
        store.cleanup()
    errors = args.requests - outcomes.get(201, 0)
    lat = np.array(latencies) if latencies else np.array([np.nan])
    print(json.dumps({
        "server": "fake" if args.fake else (args.url or args.checkpoint or "shipped model"),
        "requests": args.requests, "concurrency": args.concurrency or args.requests,
        "resolution": args.resolution, "errors": errors,
        "outcomes": {str(k): v for k, v in outcomes.items()},
        "latency_s": {"p50": round(float(np.percentile(lat, 50)), 3),
                      "p95": round(float(np.percentile(lat, 95)), 3),
                      "max": round(float(lat.max()), 3)},
        "wall_s": round(wall, 2), "requests_per_s": round(args.requests / wall, 2),
        "server_startup_s": round(startup, 2) if server is not None else None,
        "server_peak_rss_mib": {"after_startup": memory_before and round(memory_before, 1),
                                "after_load": memory_peak and round(memory_peak, 1)},
    }))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

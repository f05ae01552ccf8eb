"""``sketch2cloth serve``: the web app and the REST API on one machine.

    sketch2cloth serve [--host 127.0.0.1] [--port 5000] [--store DIR] [--checkpoint PT]
    python -m sketch2cloth.server.serve ...       # the same, without the CLI

It runs werkzeug's threaded HTTP server: fine for one person or a small team on one machine.
``--port 0`` takes a free port; the first line on stdout says which (``serving on URL``).

Production runs gunicorn, which is not a dependency of the package (install it beside it:
``pip install gunicorn``), on the same application factory (docker/Dockerfile does this)::

    SKETCH2CLOTH_STORE=/srv/sketch2cloth/store SKETCH2CLOTH_THREADS=2 \\
    SKETCH2CLOTH_QUEUE_LIMIT=16 \\
    gunicorn --workers 2 --threads 24 --timeout 300 --bind 0.0.0.0:8000 \\
        'sketch2cloth.server:create_app()'

- Each worker is a process with its own model, loaded once when it starts (no ``--preload``:
  torch does not survive a fork well). Workers x SKETCH2CLOTH_THREADS (torch's threads per
  worker) should not exceed the cores.
- Within a worker, generate and capture requests take turns at the model. At most
  QUEUE_LIMIT of them run or wait; the next is answered 503 with Retry-After at once. Give
  gunicorn more ``--threads`` than QUEUE_LIMIT, so that the spare threads answer the light
  requests (health, metadata, mesh downloads) while the queue is full; with fewer threads
  than QUEUE_LIMIT, requests wait in gunicorn's own queue instead and never get the 503.
- ``--timeout 300`` covers a request that waits its turn (QUEUE_TIMEOUT, 300 s) and then runs.
- Workers keep nothing in memory between requests: every garment is in the store folder, so
  workers on several machines behind a load balancer can share one store on a filesystem with
  working flock (a local disk, NFS).
- A worker killed at any moment loses no acknowledged garment and leaves no half-written file
  (see ``store.py``); the next worker to start cleans up after it.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from werkzeug.serving import make_server

from sketch2cloth.server import create_app


def add_serve_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``serve`` command's options."""
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (127.0.0.1)")
    parser.add_argument("--port", type=int, default=5000,
                        help="port to listen on (5000; 0 takes a free one)")
    parser.add_argument("--store", type=Path,
                        help="garment store folder (default: $SKETCH2CLOTH_STORE, else "
                             "~/.local/share/sketch2cloth/store)")
    parser.add_argument("--checkpoint", type=Path,
                        help="model checkpoint (default: $SKETCH2CLOTH_CHECKPOINT, else the "
                             "shipped model)")
    parser.add_argument("--queue-limit", type=int,
                        help="requests running or waiting for the model before 503 (64)")


def serve_app(app, host: str, port: int) -> None:
    """Serve ``app`` with werkzeug's threaded server until SIGINT or SIGTERM."""
    server = make_server(host, port, app, threaded=True)
    shown = f"[{host}]" if ":" in host else host
    print(f"serving on http://{shown}:{server.server_port}", flush=True)

    def stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()


def run_serve(args: argparse.Namespace) -> int:
    """Run the server from parsed ``add_serve_arguments`` options; returns the exit code.

    Raises:
        SettingsError, CheckpointError: bad settings, or no loadable model.
    """
    config = {"STORE": args.store, "CHECKPOINT": args.checkpoint,
              "QUEUE_LIMIT": args.queue_limit}
    app = create_app({k: v for k, v in config.items() if v is not None})
    serve_app(app, args.host, args.port)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sketch2cloth.server.serve",
                                     description="Serve the Sketch2Cloth web app and REST API.")
    add_serve_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_serve(args)
    except ValueError as error:  # settings and checkpoint errors say what is wrong
        print(f"sketch2cloth serve: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

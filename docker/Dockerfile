# Sketch2Cloth in one image: the web app and the REST API from one origin, served by gunicorn.
#
#   docker build -f docker/Dockerfile -t sketch2cloth .            # from the repository root
#   docker run -p 8000:8000 -v sketch2cloth-store:/data sketch2cloth
#
# No Docker engine runs on the development machines, so this file has not been built there.
# Its Python steps are the Makefile's, in the Makefile's order: upgrade pip, install the pinned
# CPU build of torch first (a bare `torch` requirement would pull a CUDA build of several GB),
# then the package, editable, so that models/ beside it holds the default checkpoint, exactly
# as in the README's .venv. The image leaves out the [dev] extras and adds gunicorn.

# ---- 1. the web app ------------------------------------------------------------------------
# The Makefile's `frontend` target: Node 20 (Angular 21.2, the newest that runs on it), the
# packages exactly as package-lock.json pins them, then the production build into
# frontend/dist/browser, where the server looks for it (SKETCH2CLOTH_WEB_ROOT).
FROM node:20-slim AS web
ENV NG_CLI_ANALYTICS=false
WORKDIR /src/frontend
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY frontend/ ./
RUN ./node_modules/.bin/ng build

# ---- 2. the server -------------------------------------------------------------------------
FROM python:3.11-slim AS server
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# The Makefile's TORCH. Where pip's default index would give a CUDA build of this version, pass
# the PyTorch CPU wheel index: --build-arg TORCH_INDEX="--index-url <CPU wheel index URL>".
ARG TORCH=torch==2.13.0
ARG TORCH_INDEX=
ARG GUNICORN=gunicorn==27.0.1

WORKDIR /app
COPY pyproject.toml README.md LICENSE ./
COPY backend/ backend/
# TORCH_INDEX is left unquoted on purpose: it is zero or more pip options.
RUN pip install --upgrade pip \
    && pip install ${TORCH_INDEX} "${TORCH}" \
    && pip install -e . "${GUNICORN}"

# The shipped model (the default checkpoint of every command) and the built web app.
COPY models/sketch2cloth.pt models/sketch2cloth.pt
COPY --from=web /src/frontend/dist/browser/ frontend/dist/browser/

RUN useradd --create-home --uid 10001 sketch2cloth \
    && mkdir -p /data/store && chown -R sketch2cloth /data
USER sketch2cloth

# Garments live in /data/store: mount a volume there; every container that mounts the same
# store (one machine, or a filesystem with working flock) serves the same garments.
# Two workers x two torch threads each; each worker queues at most 16 generate or capture
# requests (the 17th gets 503 with Retry-After) and keeps 8 threads for the light requests.
ENV SKETCH2CLOTH_STORE=/data/store \
    SKETCH2CLOTH_THREADS=2 \
    SKETCH2CLOTH_QUEUE_LIMIT=16
VOLUME /data
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4)"]
CMD ["gunicorn", "--workers", "2", "--threads", "24", "--timeout", "300", \
     "--bind", "0.0.0.0:8000", "--access-logfile", "-", "sketch2cloth.server:create_app()"]

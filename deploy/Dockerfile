# The walk2map worker image: the package, its shipped models, Prefect and Dask.
# Build from the repository root:  docker build -f deploy/Dockerfile -t walk2map-worker .
FROM python:3.11-slim

ENV PIP_NO_CACHE_DIR=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PREFECT_SERVER_ANALYTICS_ENABLED=false \
    W2M_INBOX=/data/inbox \
    W2M_BLOB_ROOT=/data/blobs \
    W2M_DATA_DIR=/data

RUN apt-get update && apt-get install -y --no-install-recommends libgomp1 \
    && rm -rf /var/lib/apt/lists/*

# The CPU build of torch first (the default index would pull a multi-GB CUDA build).
RUN pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

WORKDIR /opt/walk2map
COPY pyproject.toml README.md alembic.ini ./
COPY w2m_core ./w2m_core
COPY storage ./storage
COPY flows ./flows
COPY migrations ./migrations
COPY deploy ./deploy
RUN pip install . && w2m --help >/dev/null

RUN useradd --create-home --uid 10001 w2m && mkdir -p /data && chown w2m /data
USER w2m
VOLUME ["/data"]

# A process worker of the pool the deployments in deploy/prefect.yaml name.
CMD ["prefect", "worker", "start", "--pool", "w2m-pool", "--type", "process"]

# The walk2map worker image: the package (from its wheel, with its shipped models and migrations),
# Prefect, Dask and the PostgreSQL driver.
# Build from the repository root:  docker build -f deploy/Dockerfile -t walk2map-worker .
FROM python:3.11-slim

ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PREFECT_SERVER_ANALYTICS_ENABLED=false \
    W2M_INBOX=/data/inbox \
    W2M_BLOB_ROOT=/data/blobs \
    W2M_DATA_DIR=/data

RUN apt-get update && apt-get install -y --no-install-recommends libgomp1 \
    && rm -rf /var/lib/apt/lists/*

# The CPU build of torch first (the default index would pull a multi-GB CUDA build); constraints.txt
# then keeps this exact release when the wheel's dependencies are resolved.
RUN pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

# Build the wheel (with the compiled Android log reader: a compiler only for this step) and install
# it with the extras a worker needs; the sources and the compiler are gone afterwards.
WORKDIR /tmp/walk2map-src
COPY pyproject.toml setup.py README.md constraints.txt ./
COPY w2m_core ./w2m_core
COPY storage ./storage
COPY flows ./flows
COPY migrations ./migrations
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev \
    && pip wheel --no-deps --wheel-dir /tmp/dist . \
    && pip install -c constraints.txt "$(ls /tmp/dist/walk2map-*.whl)[postgres,dask]" \
    && apt-get purge -y --auto-remove gcc libc6-dev && rm -rf /var/lib/apt/lists/* \
    && cd / && rm -rf /tmp/dist /tmp/walk2map-src

# Only the deployments' file stays beside the installed package (the `deployments` service runs
# `prefect deploy --prefect-file deploy/prefect.yaml` here). The checks run outside any source folder:
# the command line starts, and the migrations shipped in the wheel upgrade an empty database.
WORKDIR /opt/walk2map
COPY deploy ./deploy
RUN cd / && w2m --help >/dev/null \
    && mkdir -p /tmp/w2m-check \
    && W2M_DATA_DIR=/tmp/w2m-check W2M_DATABASE_URL=sqlite:////tmp/w2m-check/walk2map.db w2m db upgrade \
    && rm -rf /tmp/w2m-check

RUN useradd --create-home --uid 10001 w2m && mkdir -p /data && chown w2m /data
USER w2m
VOLUME ["/data"]

# A process worker of the pool the deployments in deploy/prefect.yaml name.
CMD ["prefect", "worker", "start", "--pool", "w2m-pool", "--type", "process"]

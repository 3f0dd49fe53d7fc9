# walk2map in production shape: PostgreSQL + PostGIS, the Prefect server, and a worker.
#   docker compose -f deploy/docker-compose.yml up -d
# Set W2M_DB_PASSWORD and W2M_CONTRIBUTOR_KEY (a long random secret) in the environment or an .env
# file beside this one. The inbox is the w2m-data volume's inbox/ folder (mount your upload area
# there instead). See docs/operations.md.

services:
  db:
    image: postgis/postgis:15-3.4
    environment:
      POSTGRES_USER: w2m
      POSTGRES_PASSWORD: ${W2M_DB_PASSWORD:?set W2M_DB_PASSWORD}
      POSTGRES_DB: w2m
    volumes:
      - pgdata:/var/lib/postgresql/data
      - ./initdb:/docker-entrypoint-initdb.d:ro
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U w2m -d w2m"]
      interval: 5s
      timeout: 5s
      retries: 20
    restart: unless-stopped

  prefect-server:
    image: prefecthq/prefect:3-python3.11
    command: ["prefect", "server", "start", "--host", "0.0.0.0", "--port", "4200"]
    environment:
      PREFECT_API_DATABASE_CONNECTION_URL: postgresql+asyncpg://w2m:${W2M_DB_PASSWORD:?set W2M_DB_PASSWORD}@db:5432/prefect
      PREFECT_SERVER_ANALYTICS_ENABLED: "false"
    ports:
      - "127.0.0.1:4200:4200"
    depends_on:
      db:
        condition: service_healthy
    restart: unless-stopped

  migrate:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: walk2map-worker
    command: ["w2m", "db", "upgrade"]
    environment: &w2m-env
      W2M_DATABASE_URL: postgresql+psycopg://w2m:${W2M_DB_PASSWORD:?set W2M_DB_PASSWORD}@db:5432/w2m
      W2M_CONTRIBUTOR_KEY: ${W2M_CONTRIBUTOR_KEY:?set W2M_CONTRIBUTOR_KEY}
      W2M_INBOX: /data/inbox
      W2M_BLOB_ROOT: /data/blobs
      PREFECT_API_URL: http://prefect-server:4200/api
    depends_on:
      db:
        condition: service_healthy
    restart: "no"

  deployments:
    image: walk2map-worker
    working_dir: /opt/walk2map
    entrypoint: ["sh", "-c"]
    command:
      - >-
        prefect work-pool create w2m-pool --type process --overwrite &&
        prefect --no-prompt deploy --all --prefect-file deploy/prefect.yaml
    environment: *w2m-env
    depends_on:
      prefect-server:
        condition: service_started
      migrate:
        condition: service_completed_successfully
    restart: on-failure

  worker:
    image: walk2map-worker
    environment: *w2m-env
    volumes:
      - w2m-data:/data
    depends_on:
      deployments:
        condition: service_completed_successfully
    restart: unless-stopped

volumes:
  pgdata:
  w2m-data:

# walk2map deployments (Prefect 3). From the repository root:
#   prefect work-pool create w2m-pool --type process
#   prefect deploy --all --prefect-file deploy/prefect.yaml
#   prefect worker start --pool w2m-pool
#   prefect deployment run 'ingest/inbox'
#
# Entrypoints are module paths and `pull` is empty: a worker runs the walk2map package installed in
# its own environment (the image of deploy/Dockerfile, or `pip install .`), so no path of the
# deploying machine is baked in. Where the data lives comes from the worker's environment:
# W2M_INBOX, W2M_DATABASE_URL, W2M_BLOB_ROOT, W2M_CONTRIBUTOR_KEY (and W2M_DASK_ADDRESS for Dask).
name: walk2map
prefect-version: 3.4.0

build: null
push: null
pull: []

definitions:
  work_pool: &pool
    name: w2m-pool
    work_queue_name: default
    job_variables: {}

deployments:
  - name: inbox
    description: Ingest new recordings from the inbox (W2M_INBOX) into the database.
    entrypoint: flows.ingest:ingest
    parameters: {}
    work_pool: *pool

  - name: changed-rooms
    description: A new plan version for every room whose evidence changed.
    entrypoint: flows.reconstruct:reconstruct
    parameters: {}
    work_pool: *pool

  - name: nightly
    description: Ingest, then reconstruct, every night at 02:00 (change the timezone below).
    entrypoint: flows.nightly:nightly
    parameters: {}
    work_pool: *pool
    schedules:
      - cron: "0 2 * * *"
        timezone: "UTC"
        active: true

-- The Prefect server keeps its own state in a second database of the same server.
CREATE DATABASE prefect OWNER w2m;

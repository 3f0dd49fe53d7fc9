#!/usr/bin/env bash
# Make a local PostgreSQL + PostGIS server ready for the storage tests and print its URL.
#
# Used by `make test`: installs Debian's postgresql-15-postgis-3 when it is missing (needs root and
# the package registry), starts the cluster, creates the database `w2m_test` with PostGIS, and prints
# `postgresql+psycopg://postgres@127.0.0.1:5432/w2m_test` on stdout. On any failure it prints nothing
# on stdout and says why on stderr; the PostgreSQL tests are then skipped (or fail, in CI, where
# W2M_REQUIRE_POSTGRES=1).
set -u
say() { echo "dev-postgres: $*" >&2; }
if [ -n "${W2M_TEST_POSTGRES_URL:-}" ]; then echo "$W2M_TEST_POSTGRES_URL"; exit 0; fi
ver=$(ls /etc/postgresql 2>/dev/null | sort -n | tail -n 1)
if [ -z "$ver" ] && ! command -v pg_ctlcluster >/dev/null; then
  say "no PostgreSQL cluster on this machine"
fi
ver=${ver:-15}
if [ ! -f "/usr/share/postgresql/$ver/extension/postgis.control" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    say "installing postgresql-$ver-postgis-3"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "postgresql-$ver-postgis-3"; } >&2 \
      || { say "could not install PostGIS"; exit 0; }
  else
    say "PostGIS is not installed and this user cannot install it (apt-get install postgresql-$ver-postgis-3)"
    exit 0
  fi
fi
pg_ctlcluster --skip-systemctl-redirect "$ver" main start >/dev/null 2>&1 || true
for _ in $(seq 30); do pg_isready -q -h 127.0.0.1 -p 5432 && break; sleep 1; done
pg_isready -q -h 127.0.0.1 -p 5432 || { say "PostgreSQL does not answer on 127.0.0.1:5432"; exit 0; }
psql_() { psql -q -h 127.0.0.1 -U postgres -v ON_ERROR_STOP=1 "$@" >/dev/null 2>&1 || runuser -u postgres -- psql -q -v ON_ERROR_STOP=1 "$@" >/dev/null; }
psql_ -d postgres -c "DROP DATABASE IF EXISTS w2m_test WITH (FORCE)" -c "CREATE DATABASE w2m_test" \
  || { say "could not create the database w2m_test"; exit 0; }
psql_ -d w2m_test -c "CREATE EXTENSION IF NOT EXISTS postgis" || { say "could not enable PostGIS"; exit 0; }
echo "postgresql+psycopg://postgres@127.0.0.1:5432/w2m_test"

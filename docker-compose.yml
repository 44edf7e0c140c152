# sphlab on one Docker host: redis + postgres + api + N workers sharing one results volume.
#   docker compose up -d --build            # then: docker compose exec api python -m sphapi.admin create-user me --admin
#   docker compose up -d --scale worker=4   # more simulations at once (each worker owns its cores)
# Workers on other machines: see docs/service.md, "Several machines".
x-common: &common
  build: .
  image: sphlab:latest
  environment: &env
    SPHLAB_BROKER_URL: redis://redis:6379/0
    SPHLAB_DATABASE_URL: postgresql+psycopg://sphlab:sphlab@postgres:5432/sphlab
    SPHLAB_RESULTS_DIR: /data/results
    SPHLAB_WORKER_CONCURRENCY: "1"
    SPHLAB_WORKER_CORES: "${SPHLAB_WORKER_CORES:-4}"
  volumes:
    - results:/data/results
  depends_on:
    redis:
      condition: service_healthy
    postgres:
      condition: service_healthy
  restart: unless-stopped

services:
  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec", "--maxmemory-policy", "noeviction"]
    volumes:
      - redis:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      retries: 10
    restart: unless-stopped

  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: sphlab
      POSTGRES_PASSWORD: sphlab
      POSTGRES_DB: sphlab
    volumes:
      - postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "sphlab"]
      interval: 5s
      retries: 10
    restart: unless-stopped

  api:
    <<: *common
    command: ["python", "-m", "uvicorn", "sphapi.main:app", "--host", "0.0.0.0", "--port", "8000"]
    ports:
      - "8000:8000"

  worker:
    <<: *common
    # concurrency x NUMBA_NUM_THREADS = SPHLAB_WORKER_CORES (one owner of the cores)
    command: ["sh", "-c", "NUMBA_NUM_THREADS=$${SPHLAB_WORKER_CORES} exec python -m celery -A sphworker.celery_app worker -P prefork -c $${SPHLAB_WORKER_CONCURRENCY} -Q sphlab --without-gossip --without-mingle -l INFO"]
    stop_grace_period: 60s

volumes:
  results:
  redis:
  postgres:

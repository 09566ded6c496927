# One coordinator with a data volume and N workers on one Docker host:
#   echo "$(openssl rand -hex 24)" > deploy/compose/token
#   docker compose -f deploy/compose/compose.yaml up --scale worker=4
# Renders land in the "renders" volume; the dashboard is on http://localhost:7879/.
services:
  coordinator:
    build: {context: ../.., dockerfile: deploy/docker/Dockerfile}
    image: umbra:0.2.0
    command: ["umbra-coordinator", "--listen", "0.0.0.0:7878", "--http", "0.0.0.0:7879",
              "--data", "/var/lib/umbra/data", "--output-root", "/srv/renders",
              "--token-file", "/run/secrets/umbra-token", "--log-json"]
    ports: ["7878:7878", "7879:7879"]
    volumes: ["data:/var/lib/umbra/data", "renders:/srv/renders"]
    secrets: [umbra-token]
    stop_grace_period: 30s
    healthcheck:
      # bash's /dev/tcp: the image carries no HTTP client.
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/7879 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ok <&3"]
      interval: 10s
      timeout: 3s
      retries: 3
  worker:
    image: umbra:0.2.0
    depends_on: {coordinator: {condition: service_healthy}}
    command: ["umbra-worker", "--coordinator", "coordinator:7878",
              "--token-file", "/run/secrets/umbra-token", "--cache", "/var/lib/umbra/cache",
              "--cache-size", "20", "--health", "0.0.0.0:7880", "--log-json"]
    secrets: [umbra-token]
    # SIGTERM: the worker hands its lease back and leaves; give a tile time to stop.
    stop_grace_period: 30s
volumes:
  data: {}
  renders: {}
secrets:
  umbra-token: {file: ./token}

# One saic experiment in five containers on a private network of the project's own:
#   docker/build-image.sh                      # the image saic:latest (base cached, seconds)
#   docker compose -p saic -f docker/compose.yaml up --exit-code-from coordinator
#   docker compose -p saic -f docker/compose.yaml run --rm ctl channel set --bits 1  # meanwhile
#   docker compose -p saic -f docker/compose.yaml down -v
# (`docker-compose` where the Compose plugin is missing, as with Debian's docker-compose 1.29.)
# --exit-code-from coordinator (it implies --abort-on-container-exit) ends `up` with the
# coordinator's status: 0 once the result is written and everyone acknowledged the end of the
# run; 3 when a process was lost (named in its log), 2 for bad input.
# Results (result.pb/.json, codebook_agent*, qtable_*, greedy_execution_returns.csv) and one log per
# process (environment.log, channel.log, agent1.log, agent2.log, coordinator.log) land in
# SAIC_OUT (default docker/out; a relative path is taken from this file's folder), the folder
# that every process shares as /out, as with launch/run-local.sh. Logs are appended to, results
# replaced.
# Settings (environment variables or docker/.env):
#   SAIC_IMAGE (saic:latest)  SAIC_OUT (./out)  SAIC_CONFIG_DIR (./configs, mounted as /config)
#   SAIC_CONFIG (small.pbtxt, a file in SAIC_CONFIG_DIR; the presets: SAIC_CONFIG_DIR=../launch/configs
#   SAIC_CONFIG=best.pbtxt)  SAIC_SCHEME (pac)  SAIC_BITS (1)  SAIC_SEED (1)  SAIC_DOMAIN (7)
#   SAIC_TIMEOUT_S (30)  SAIC_COORDINATOR_ARGS (more coordinator flags, e.g.
#   "--lanes 16 --episodes 20000" or "--rate-set 1 2 --greedy-episodes 100000")
#   SAIC_CHECKPOINT (./checkpoint, the host folder mounted as /checkpoint)
#   SAIC_CHECKPOINT_EVERY (2000 lockstep steps)  SAIC_RESTART_WAIT_S (120)
#   SAIC_RESTART (on-failure:5)  SAIC_USER (0:0, the owner of the files written to SAIC_OUT)
#   SAIC_WEB_PORT (8080: the live view at http://127.0.0.1:8080/, on the host's loopback only)
#   SAIC_WEB_TOKEN_FILE (./web-token: the token writes need, made once with
#   `head -c 24 /dev/urandom | base64 > docker/web-token`)
# Resumable: every process checkpoints into SAIC_CHECKPOINT/<its name>/ (saic-entry passes
# --checkpoint-dir /checkpoint). A container that dies (kill -9, OOM, crash) is started again
# by its restart policy, its process rejoins from its folder, the coordinator holds the run and
# resumes it from the common checkpoint: the result is the same as without the crash. A process
# that succeeded removes its folder (the next run starts afresh); after a failed run the folders
# stay and the same settings resume it (remove SAIC_CHECKPOINT for a fresh run).
# `up --exit-code-from coordinator` stops every container as soon as one exits, restart policy
# or not: it suits a run that nobody kills. A run that rides out crashes (docker/README.md):
#   docker compose -p saic -f docker/compose.yaml up -d
#   docker/wait.sh -p saic          # until the coordinator has exited for good; its exit code
# or `up --exit-code-from coordinator coordinator` (attached to the coordinator only: the other
# four may die and come back; the coordinator's own death still ends `up`).
# DDS: docker/dds.xml (mounted over the image's copy): multicast off, unicast peers by service
# name, only on the network below, which is internal (Docker forwards nothing out of it).
x-saic: &saic
  image: ${SAIC_IMAGE:-saic:latest}
  user: ${SAIC_USER:-0:0}
  init: true
  networks: [dds]
  volumes:
    - ${SAIC_OUT:-./out}:/out
    - ${SAIC_CHECKPOINT:-./checkpoint}:/checkpoint
    - ${SAIC_CONFIG_DIR:-./configs}:/config:ro
    - ./dds.xml:/etc/saic/dds.xml:ro
  # A container whose process dies (exit code != 0: 137 after kill -9) is started again, at
  # most 5 times (Docker backs off from 0.1 s, doubling, while it keeps failing within 10 s);
  # it rejoins the run from its checkpoint folder. A process that fails for a real reason (bad
  # input, exit 2; a peer lost for good, exit 3) is restarted too, and fails again: the bound
  # ends it. `docker stop` / `compose stop` / `down` never restart. SAIC_RESTART=no: no restart.
  restart: ${SAIC_RESTART:-on-failure:5}
  stop_grace_period: 5s
  # Docker's DNS (127.0.0.11) answers for the services; a name it does not know (a peer not
  # started yet) it forwards upstream, by default to the host's resolver, even from an internal
  # network (Docker 20.10), and says "no such name" only after 20 s. Upstream 127.0.0.1 (the
  # container's own loopback, where nothing listens) keeps every lookup inside the container,
  # and the options make a miss fail fast.
  dns: ["127.0.0.1"]
  dns_opt: ["timeout:1", "attempts:1"]

services:
  environment:
    <<: *saic
    environment: {SAIC_LOG: /out/environment.log, SAIC_HOLD_FOR: coordinator, SAIC_CHECKPOINT_DIR: /checkpoint}
    command: >-
      saic-environment --config /config/${SAIC_CONFIG:-small.pbtxt} --domain ${SAIC_DOMAIN:-7}
      --out /out --timeout-s ${SAIC_TIMEOUT_S:-30}
  channel:
    <<: *saic
    environment: {SAIC_LOG: /out/channel.log, SAIC_HOLD_FOR: coordinator, SAIC_CHECKPOINT_DIR: /checkpoint}
    command: >-
      saic-channel --config /config/${SAIC_CONFIG:-small.pbtxt} --domain ${SAIC_DOMAIN:-7}
      --timeout-s ${SAIC_TIMEOUT_S:-30}
  agent-1:
    <<: *saic
    environment: {SAIC_LOG: /out/agent1.log, SAIC_HOLD_FOR: coordinator, SAIC_CHECKPOINT_DIR: /checkpoint}
    command: >-
      saic-agent --id 1 --config /config/${SAIC_CONFIG:-small.pbtxt} --domain ${SAIC_DOMAIN:-7}
      --out /out --timeout-s ${SAIC_TIMEOUT_S:-30}
  agent-2:
    <<: *saic
    environment: {SAIC_LOG: /out/agent2.log, SAIC_HOLD_FOR: coordinator, SAIC_CHECKPOINT_DIR: /checkpoint}
    command: >-
      saic-agent --id 2 --config /config/${SAIC_CONFIG:-small.pbtxt} --domain ${SAIC_DOMAIN:-7}
      --out /out --timeout-s ${SAIC_TIMEOUT_S:-30}
  coordinator:
    <<: *saic
    environment: {SAIC_LOG: /out/coordinator.log, SAIC_CHECKPOINT_DIR: /checkpoint}
    depends_on: [environment, channel, agent-1, agent-2]
    command: >-
      saic-coordinator --config /config/${SAIC_CONFIG:-small.pbtxt} --domain ${SAIC_DOMAIN:-7}
      --scheme ${SAIC_SCHEME:-pac} --bits ${SAIC_BITS:-1} --seed ${SAIC_SEED:-1} --out /out
      --timeout-s ${SAIC_TIMEOUT_S:-30} --checkpoint-every ${SAIC_CHECKPOINT_EVERY:-2000}
      --restart-wait-s ${SAIC_RESTART_WAIT_S:-120} ${SAIC_COORDINATOR_ARGS:-}
  # saic-web, the live view (profile web: `--profile web up -d`, then http://127.0.0.1:8080/):
  # published on the host's loopback only (127.0.0.1:SAIC_WEB_PORT). In its container it
  # listens on every address (the published port reaches it on the web network), so it needs
  # the token (SAIC_WEB_TOKEN_FILE) for writes; the page asks for it. DDS only on the dds
  # network (SAIC_DDS_VIA). It stays after the run, showing the result, until `down` (with `up
  # --exit-code-from coordinator` it would stop with the coordinator).
  web:
    <<: *saic
    profiles: [web]
    networks: [dds, web]
    ports: ["127.0.0.1:${SAIC_WEB_PORT:-8080}:${SAIC_WEB_PORT:-8080}"]
    volumes:
      - ${SAIC_OUT:-./out}:/out
      - ./dds.xml:/etc/saic/dds.xml:ro
      - ${SAIC_WEB_TOKEN_FILE:-./web-token}:/etc/saic/web-token:ro
    environment: {SAIC_LOG: /out/web.log, SAIC_DDS_VIA: coordinator}
    command: >-
      saic-web --domain ${SAIC_DOMAIN:-7} --port ${SAIC_WEB_PORT:-8080} --bind 0.0.0.0
      --token-file /etc/saic/web-token
  # saic-ctl against the running experiment, e.g.
  #   docker compose -f docker/compose.yaml run --rm ctl channel set --bits 1
  #   docker compose -f docker/compose.yaml run --rm ctl status
  # Not started by `up` (profile tools). It is nobody's peer: it names the five services and
  # they learn its address from its announcement.
  ctl:
    image: ${SAIC_IMAGE:-saic:latest}
    init: true
    profiles: [tools]
    networks: [dds]
    volumes:
      - ./dds.xml:/etc/saic/dds.xml:ro
    environment: {SAIC_PEER_WAIT_S: "10"}
    dns: ["127.0.0.1"]
    dns_opt: ["timeout:1", "attempts:1"]
    entrypoint: [saic-entry, saic-ctl, --domain, "${SAIC_DOMAIN:-7}"]
    command: status

networks:
  dds:
    internal: true
  # saic-web's way to the host's published port only: no masquerading, so nothing from it
  # reaches beyond the host.
  web:
    driver_opts:
      com.docker.network.bridge.enable_ip_masquerade: "false"

# The saic image: every binary of the project (saic-environment, saic-channel, saic-agent,
# saic-coordinator, saic-ctl, saic-lab) on the Debian bookworm base of docker/build-base.sh.
# No package is installed here (no apt, nothing fetched): the base already holds the runtime
# libraries, and the binaries come from the host's build, staged by docker/build-image.sh,
# which is the way to build it:
#   docker/build-image.sh [--build DIR] [--tag saic:latest]
# The build context is that script's staging folder, not the repository.
# The settings come first and the one COPY last: on this engine (legacy builder,
# fuse-overlayfs) every step costs seconds, so a rebuild with new binaries redoes one step.
ARG BASE=saic-base:latest
FROM ${BASE}
# Every process uses the containers' DDS configuration (unicast peers by service name, no
# multicast); docker/compose.yaml mounts docker/dds.xml over it, so edits need no rebuild.
ENV CYCLONEDDS_URI=file:///etc/saic/dds.xml
WORKDIR /out
ENTRYPOINT ["/usr/local/bin/saic-entry"]
CMD ["/bin/bash"]
# root/ of the staging folder: /usr/local/bin (the six binaries and saic-entry) and /etc/saic
# (dds.xml, configs/, binaries.sha256, source: the work tree's git describe).
COPY root/ /

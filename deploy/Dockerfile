# gamatr from source: a Release build on a Debian 12 base, then a runtime
# image with only the runtime packages and the binaries.
#   docker build -f deploy/Dockerfile -t gamatr .
# BASE may point at a local Debian 12 image (e.g. one made by debootstrap).
ARG BASE=debian:bookworm

FROM ${BASE} AS build
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN /src/scripts/install-deps.sh
COPY . /src
RUN cmake -S /src -B /src/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DGAMATR_BUILD_TESTS=OFF -DGAMATR_PYTHON=OFF \
 && cmake --build /src/build

FROM ${BASE}
COPY scripts/install-deps.sh /opt/gamatr/scripts/install-deps.sh
RUN /opt/gamatr/scripts/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/ /opt/gamatr/bin/
COPY deploy/ /opt/gamatr/deploy/
ENV PATH=/opt/gamatr/bin:$PATH
WORKDIR /opt/gamatr

FROM gcr.io/oss-fuzz-base/base-builder
RUN apt-get update && apt-get install -y --no-install-recommends cmake ninja-build zip \
    libeigen3-dev libboost-dev libmpfr-dev libgmp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
COPY . $SRC/qmpc
WORKDIR $SRC/qmpc
COPY .clusterfuzzlite/build.sh $SRC/

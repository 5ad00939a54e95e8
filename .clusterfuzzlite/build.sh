#!/bin/bash -eu
exec "$SRC/qmpc/fuzz/oss-fuzz-build.sh"

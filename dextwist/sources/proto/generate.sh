#!/bin/sh
# Regenerate dextwist/sources/_proto/ from handtracking.proto (run from anywhere).
# The committed modules were made with grpcio-tools 1.62.3 (protoc 25, "Protobuf Python Version 4.25"),
# the same generation as avp-stream's own, so they import under protobuf >= 4.25 (checked up to 7.x)
# and grpcio >= 1.60; newer grpcio-tools emit modules that demand a runtime at least as new as themselves:
#   pip install --target /tmp/gt162 --no-deps grpcio-tools==1.62.3
#   PYTHONPATH=/tmp/gt162 sh dextwist/sources/proto/generate.sh
set -e
here="$(cd "$(dirname "$0")" && pwd)"
out="$here/../_proto"
python -m grpc_tools.protoc -I"$here" --python_out="$out" --grpc_python_out="$out" --pyi_out="$out" \
  handtracking.proto
# the gRPC plugin writes an absolute import; make it relative to the package
sed -i 's/^import handtracking_pb2 as handtracking__pb2$/from . import handtracking_pb2 as handtracking__pb2/' \
  "$out/handtracking_pb2_grpc.py"

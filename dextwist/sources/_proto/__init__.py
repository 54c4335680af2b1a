"""Generated gRPC/protobuf modules of ``dextwist/sources/proto/handtracking.proto`` (do not edit;
regenerate with ``dextwist/sources/proto/generate.sh``)."""

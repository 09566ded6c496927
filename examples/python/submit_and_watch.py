#!/usr/bin/python3
"""Submit a scene (a sequence) to an Umbra coordinator and watch it to the end, from Python.

What a pipeline script does with the farm's wire contract (proto/umbra/v1/), using Debian's
python3-grpcio and stubs generated from the .proto files (the build makes them in
build/examples/python/; see examples/python/README.md):

    PYTHONPATH=build/examples/python /usr/bin/python3 examples/python/submit_and_watch.py \
        scenes/manhole/scene.json --coordinator 127.0.0.1:7878 --frames 1-3 \
        --resolution 160x90 --spp 16 -o manhole/py.####.exr

Exit status 0 when every frame is written, 1 if the job fails or is cancelled, 2 on bad input.
"""
import argparse
import hashlib
import json
import os
import re
import sys

import grpc

from umbra.v1 import assets_pb2, assets_pb2_grpc, common_pb2, jobs_pb2, jobs_pb2_grpc

CHUNK = 1 << 20  # the farm's chunk size: gRPC's default message limit is 4 MB


def frame_names(pattern, first, last):
    """'smoke.####.vdb' -> the names of frames first..last; other names unchanged."""
    match = re.search(r"#+", pattern)
    if not match:
        return [pattern]
    width = len(match.group(0))
    return [pattern[:match.start()] + str(f).zfill(width) + pattern[match.end():]
            for f in range(first, last + 1)]


def scene_files(scene, first, last):
    """Every file the scene names: values of "file" keys anywhere (keyframes included)."""
    found = []

    def walk(node):
        if isinstance(node, dict):
            for key, value in node.items():
                if key == "file" and isinstance(value, str):
                    found.extend(frame_names(value, first, last))
                else:
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(scene)
    return sorted(set(found))


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(CHUNK), b""):
            h.update(block)
    return h.hexdigest()


def upload(stub, path, digest, size, metadata):
    def chunks():
        yield assets_pb2.UploadBlobChunk(header=assets_pb2.UploadBlobHeader(sha256=digest, size=size))
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(CHUNK), b""):
                yield assets_pb2.UploadBlobChunk(data=block)
    stub.UploadBlob(chunks(), metadata=metadata)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--coordinator", default=os.environ.get("UMBRA_COORDINATOR", "127.0.0.1:7878"))
    ap.add_argument("--token-file", default=os.environ.get("UMBRA_TOKEN_FILE"))
    ap.add_argument("--frames", help="A-B (default: the scene's render.frames)")
    ap.add_argument("--resolution", help="WxH")
    ap.add_argument("--spp", type=int, default=0)
    ap.add_argument("--tile", type=int, default=64)
    ap.add_argument("--priority", type=int, default=0)
    ap.add_argument("-o", "--output", required=True, help="pattern under the output root, #### = frame")
    a = ap.parse_args()

    with open(a.scene) as f:
        scene = json.load(f)
    declared = scene.get("render", {}).get("frames")
    if a.frames:
        first, _, last = a.frames.partition("-")
        first, last = int(first), int(last or first)
    elif declared:
        first, last = int(declared[0]), int(declared[1])
    else:
        first = last = 1
    spec = common_pb2.JobSpec(first_frame=first, last_frame=last, spp=a.spp, seed=-1, tile=a.tile,
                              sample_splits=1, priority=a.priority, output=a.output)
    if a.resolution:
        w, _, h = a.resolution.partition("x")
        spec.width, spec.height = int(w), int(h)

    metadata = []
    if a.token_file:
        with open(a.token_file) as f:
            metadata = [("authorization", "Bearer " + f.read().strip())]
    channel = grpc.insecure_channel(a.coordinator, options=[
        ("grpc.max_receive_message_length", 16 << 20), ("grpc.max_send_message_length", 16 << 20)])
    assets = assets_pb2_grpc.AssetServiceStub(channel)
    jobs = jobs_pb2_grpc.JobServiceStub(channel)

    # Content-addressed: ask which blobs the coordinator lacks, upload only those.
    folder = os.path.dirname(os.path.abspath(a.scene))
    files = [(os.path.basename(a.scene), os.path.abspath(a.scene))]
    for name in scene_files(scene, first, last):
        files.append((name, os.path.join(folder, name)))
    listed = []
    for name, path in files:
        if not os.path.isfile(path):
            print(f"error: {a.scene}: the scene names {name}, which is not at {path}", file=sys.stderr)
            return 2
        listed.append(common_pb2.Asset(name=name, sha256=sha256_of(path), size=os.path.getsize(path)))
    missing = set(assets.HasBlobs(assets_pb2.HasBlobsRequest(sha256=[x.sha256 for x in listed]),
                                  metadata=metadata).missing)
    sent = set()
    for (name, path), asset in zip(files, listed):
        if asset.sha256 in missing and asset.sha256 not in sent:
            upload(assets, path, asset.sha256, asset.size, metadata)
            sent.add(asset.sha256)
    print(f"{len(listed)} assets, {len(sent)} uploaded", file=sys.stderr)

    try:
        job_id = jobs.SubmitJob(jobs_pb2.SubmitJobRequest(spec=spec, scene=files[0][0], assets=listed),
                                metadata=metadata).job_id
    except grpc.RpcError as e:
        print(f"error: submit: {e.details()}", file=sys.stderr)
        return 2
    print(job_id, flush=True)  # the job id first, as `umbra submit` does

    final = None
    for status in jobs.WatchJob(jobs_pb2.WatchJobRequest(job_id=job_id), metadata=metadata):
        final = status
        print(f"{job_id}: {common_pb2.JobState.Name(status.state)} tasks {status.tasks_done}/"
              f"{status.tasks_total} frames {status.frames_done}/{status.frames_total}",
              file=sys.stderr, flush=True)
    if final is None or final.state != common_pb2.JOB_DONE:
        print(f"{job_id} did not finish: {final.error if final else 'no status'}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The artifact folders of one stage that a run folder's last `runner run`
planned, from its index.json (runner/README.md, "The run folder"). A run
folder can hold other artifacts of the same stage too: those of earlier runs
with other settings, or ones hard-linked in for reuse; a glob over
artifacts/STAGE would mix them in. Jobs that have not finished (pending,
running, failed) have no artifact yet and are left out."""
import json
import pathlib


def planned_artifacts(run_dir, stage):
    index = json.loads(pathlib.Path(run_dir, "index.json").read_text())
    for job in sorted(index["jobs"].values(), key=lambda j: j["artifact"]):
        artifact = pathlib.Path(run_dir, job["artifact"])
        if job["stage"] == stage and (artifact / "meta.json").exists():
            yield artifact

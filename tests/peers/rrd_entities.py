"""Lists what a Rerun recording holds, read with Rerun's own Python SDK (rerun-sdk), and prints it as JSON.

Usage: rrd_entities.py RECORDING.rrd

Output: {"entities": {path: {"archetypes": [...], "static": bool, "timelines": [...],
"ros_time": [ns, ...], "components": {component: [value per row that has it, ...]}}}}, the rows of all
the entity's chunks in ros_time order (static rows first). Image and grid payloads (`...:buffer`,
`...:data`) are left out.
"""

import json
import sys

import pyarrow as pa
from rerun.experimental import RrdReader


def main(path):
    entities = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        entity = entities.setdefault(
            chunk.entity_path,
            {"archetypes": set(), "static": False, "timelines": set(), "rows": []},
        )
        entity["static"] |= chunk.is_static
        entity["timelines"].update(chunk.timeline_names)
        times = None
        if "ros_time" in batch.schema.names:
            times = batch.column("ros_time").cast(pa.int64()).to_pylist()
        components = {}
        for field, column in zip(batch.schema, batch.columns):
            meta = {k.decode(): v.decode() for k, v in (field.metadata or {}).items()}
            if meta.get("rerun:kind") != "data":
                continue
            if "rerun:archetype" in meta:
                entity["archetypes"].add(meta["rerun:archetype"].removeprefix("rerun.archetypes."))
            name = meta["rerun:component"]
            if not name.endswith((":buffer", ":data")):
                components[name] = column.to_pylist()
        for row in range(batch.num_rows):
            entity["rows"].append(
                (times[row] if times else None, {k: v[row] for k, v in components.items()})
            )
    out = {}
    for name, entity in entities.items():
        rows = sorted(entity["rows"], key=lambda r: (r[0] is not None, r[0] or 0))
        merged = {}
        for _, values in rows:
            for k, v in values.items():
                if v is not None:  # rows of other archetypes batched into the same chunk
                    merged.setdefault(k, []).append(v)
        out[name] = {
            "archetypes": sorted(entity["archetypes"]),
            "static": entity["static"],
            "timelines": sorted(entity["timelines"]),
            "ros_time": [t for t, _ in rows if t is not None],
            "components": merged,
        }
    json.dump({"entities": out}, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])

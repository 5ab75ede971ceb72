#!/usr/bin/env python3
"""Validates MQTT messages against the telemetry contract (docs/telemetry/*.schema.json).

Usage: check-telemetry.py SCHEMA_DIR FILE...
Each FILE holds lines as `mosquitto_sub -v` prints them: the topic, a space, the payload.
Every message under tvac/v1/ must be valid JSON that its topic's schema accepts; a status must
name the bench of its topic. Prints one line per message that is not, and a count per topic kind;
exits 1 if any was not. An independent check: python3-jsonschema, not the bench's own code.
"""
import json
import re
import sys

import jsonschema

TOPICS = [
    (re.compile(r"^tvac/v1/([^/]+)/status$"), "status"),
    (re.compile(r"^tvac/v1/([^/]+)/verdict$"), "verdict"),
    (re.compile(r"^tvac/v1/([^/]+)/run/[0-9a-f-]{36}/(sample|progress|event|verdict)$"), None),
]


def main():
    if len(sys.argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    schema_dir = sys.argv[1]
    validators = {}
    for kind in ("status", "sample", "progress", "event", "verdict"):
        with open(f"{schema_dir}/{kind}.schema.json", encoding="utf-8") as f:
            schema = json.load(f)
        jsonschema.Draft202012Validator.check_schema(schema)
        validators[kind] = jsonschema.Draft202012Validator(schema)
    counts, bad = {}, 0
    for path in sys.argv[2:]:
        with open(path, encoding="utf-8") as f:
            for number, line in enumerate(f, 1):
                line = line.rstrip("\n")
                if not line.startswith("tvac/v1/"):
                    continue
                topic, _, payload = line.partition(" ")
                kind, bench = None, None
                for pattern, fixed in TOPICS:
                    m = pattern.match(topic)
                    if m:
                        bench, kind = m.group(1), fixed or m.group(2)
                        break
                where = f"{path}:{number}: {topic}"
                if kind is None:
                    print(f"{where}: a topic the contract does not have")
                    bad += 1
                    continue
                counts[kind] = counts.get(kind, 0) + 1
                try:
                    message = json.loads(payload)
                except json.JSONDecodeError as e:
                    print(f"{where}: not JSON ({e})")
                    bad += 1
                    continue
                errors = sorted(validators[kind].iter_errors(message), key=lambda e: list(e.path))
                for e in errors:
                    at = "/".join(str(p) for p in e.path) or "(the message)"
                    print(f"{where}: {at}: {e.message}")
                bad += 1 if errors else 0
                if kind == "status" and message.get("bench") != bench:
                    print(f"{where}: bench {message.get('bench')!r} under the topic of {bench!r}")
                    bad += 1
    print("checked " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) +
          f"; {bad} not as docs/telemetry says")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Seeds every fuzz target's corpus from scenes/*.json (make fuzz runs it): the scene files as
they are (scene_json, url_params), each scene as an OBJ point cloud with its springs as polylines
under each connection rule (obj_import), and the scenes' numbers as the CLI's flag values and
--edit schedules (cli_numbers). Usage: seeds.py SCENES_DIR CORPUS_DIR"""
import json, pathlib, sys

scenes, corpus = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
def put(target, name, data):
    d = corpus / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())

for f in sorted(scenes.glob("*.json")):
    text, s = f.read_text(), json.loads(f.read_text())
    put("scene_json", f.name, text)
    put("url_params", f.name, text)
    obj = "".join(f"v {p['position'][0]!r} {p['position'][1]!r} {p['position'][2]!r}\n" for p in s["particles"])
    obj += "".join(f"l {sp['a'] + 1} {sp['b'] + 1}\n" for sp in s["springs"][:200])
    for rule in range(5):
        put("obj_import", f"{f.stem}-{rule}.obj", bytes([rule]) + obj.encode())
    numbers = {repr(float(v)) for v in (s.get("simulation") or {}).values() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    env = s.get("environment") or {}
    numbers |= {repr(float(v)) for v in env.values() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    for k, x in enumerate(sorted(numbers)):
        put("cli_numbers", f"{f.stem}-s{k}", b"\x00" + x.encode())
        put("cli_numbers", f"{f.stem}-p{k}", b"\x01" + x.encode())
    g = env.get("gravity", [0, -9.81, 0])
    edit = f"t=3,gravity={g[0]},{g[1]},{g[2]},drag={env.get('drag', 0)},mass=1:2,pin=0,box=none"
    put("cli_numbers", f"{f.stem}-edit", b"\x03" + edit.encode())
for k, c in enumerate(["none", "edges", "k-nearest=12", "radius=0.25"]):
    put("cli_numbers", f"connect-{k}", b"\x02" + c.encode())

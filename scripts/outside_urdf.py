#!/usr/bin/env python3
"""From outside: the release binary over HTTP with the Franka hand registered from its URDF.

A box and a cylinder are sampled here (not by the planner), operator grasps are the centres
of opposite faces chosen here; the plan asks for a table (`support`) under a new box, and
each returned configuration is judged here, independently of the planner: the URDF's
collision boxes placed by the returned palm pose and finger joint (forward kinematics
written out below from the file's numbers) must stay above the table and out of the box
shrunk by 4 mm. Run from the repository's root after `cargo build --release`:
`python3 scripts/outside_urdf.py`.
"""
import json, math, os, random, subprocess, tempfile, time, urllib.request

PORT = 18412
BASE = f"http://127.0.0.1:{PORT}"


def call(method, path, body=None):
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(BASE + path, data=data, method=method,
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req) as r:
            return r.status, json.loads(r.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def box_cloud(size, n, rng, noise=0.0005):
    """Points on the five visible faces of a box standing on z = 0 (centred at x = y = 0)."""
    hx, hy, hz = (s / 2 for s in size)
    faces = [(hy * hz, 0), (hx * hz, 1), (hx * hy, 2)]
    total = sum(a for a, _ in faces)
    pts = []
    while len(pts) < n:
        pick, axis = rng.uniform(0, total), 2
        for a, k in faces:
            if pick <= a:
                axis = k
                break
            pick -= a
        h = [hx, hy, hz]
        p = [rng.uniform(-h[k], h[k]) for k in range(3)]
        p[axis] = h[axis] if rng.random() < 0.5 else -h[axis]
        if p[2] <= -hz + 1e-9:
            continue
        pts.append([p[0] + rng.gauss(0, noise), p[1] + rng.gauss(0, noise), p[2] + hz + rng.gauss(0, noise)])
    return pts


def nearest(pts, q):
    return min(range(len(pts)), key=lambda i: sum((pts[i][k] - q[k]) ** 2 for k in range(3)))


def quat_rot(q, v):
    w, x, y, z = q
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return [sum(r[i][k] * v[k] for k in range(3)) for i in range(3)]


# franka_hand.urdf: palm box (origin, size) in panda_hand; fingers hang at z = 0.0584 and
# slide along ±y by the finger joint; their boxes in their own frames (the right one turned
# by π about z).
PALM = ([-0.00001, -0.001782, 0.020019], [0.063252, 0.204416, 0.091887])
LEFT = ([0.000008, 0.013135, 0.02699], [0.020974, 0.026536, 0.053717])
RIGHT = ([-0.000008, -0.013135, 0.02699], [0.021003, 0.026429, 0.053767])


def boxes(config):
    q = config["pose"]["rotation"]
    t = config["pose"]["position"]
    d = config["joints"]["panda_finger_joint1"]
    out = []
    for (o, size), shift in [(PALM, [0, 0, 0]), (LEFT, [0, d, 0.0584]), (RIGHT, [0, -d, 0.0584])]:
        c = [o[k] + shift[k] for k in range(3)]
        corners = []
        for m in range(8):
            local = [c[k] + (size[k] / 2 if m >> k & 1 else -size[k] / 2) for k in range(3)]
            w = quat_rot(q, local)
            corners.append([w[k] + t[k] for k in range(3)])
        out.append(corners)
    return out


def overlaps(corners, half):
    """Whether a box (its 8 world corners) overlaps the axis-aligned box |p - c| <= half
    centred at (0, 0, half_z), by separating axes."""
    c0 = [0.0, 0.0, half[2] + 0.004]
    centre = [sum(p[k] for p in corners) / 8 for k in range(3)]
    axes_b = [[corners[1][k] - corners[0][k] for k in range(3)],
              [corners[2][k] - corners[0][k] for k in range(3)],
              [corners[4][k] - corners[0][k] for k in range(3)]]
    def unit(v):
        n = math.sqrt(sum(x * x for x in v)) or 1.0
        return [x / n for x in v]
    axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] + [unit(a) for a in axes_b]
    for i in range(3):
        for j in range(3):
            a, b = [[1, 0, 0], [0, 1, 0], [0, 0, 1]][i], unit(axes_b[j])
            cr = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
            if sum(x * x for x in cr) > 1e-12:
                axes.append(unit(cr))
    for ax in axes:
        proj = [sum(p[k] * ax[k] for k in range(3)) for p in corners]
        r_a = sum(half[k] * abs(ax[k]) for k in range(3))
        ca = sum(c0[k] * ax[k] for k in range(3))
        if max(proj) < ca - r_a or min(proj) > ca + r_a:
            return False
    return True


def main():
    rng = random.Random(5)
    tmp = tempfile.mkdtemp()
    server = subprocess.Popen(["./target/release/grasp-synth", "serve", "--bind", f"127.0.0.1:{PORT}",
                               "--database", os.path.join(tmp, "db.sqlite")],
                              stdout=open(os.path.join(tmp, "log"), "w"), stderr=subprocess.STDOUT)
    try:
        for _ in range(100):
            try:
                if call("GET", "/healthz")[0] == 200:
                    break
            except OSError:
                time.sleep(0.1)
        urdf = open("tests/data/hands/franka_hand.urdf").read()
        st, hand = call("POST", "/v1/hands", {"name": "panda", "plugin": "urdf", "params": {
            "urdf": urdf, "palm_link": "panda_hand", "fingers": [
                {"tip_link": "panda_leftfinger", "contact": [0, 0, 0.05], "normal": [0, -1, 0]},
                {"tip_link": "panda_rightfinger", "contact": [0, 0, 0.05], "normal": [0, 1, 0]}]}})
        print("register:", st, "collision bodies", hand["parsed"]["collision_bodies"],
              "unchecked", hand["parsed"]["unchecked_links"])
        examples = []
        for k in range(8):
            size = [rng.uniform(0.03, 0.06), rng.uniform(0.03, 0.06), rng.uniform(0.04, 0.08)]
            pts = box_cloud(size, 800, rng)
            axis = k % 2
            a = [0.0, 0.0, size[2] * 0.7]
            b = list(a)
            a[axis], b[axis] = -size[axis] / 2, size[axis] / 2
            examples.append({"object": {"points": pts}, "contacts": [nearest(pts, a), nearest(pts, b)],
                             "operator": "outside"})
        st, body = call("POST", "/v1/hands/panda/examples:batch", examples)
        print("examples:", st, len(body.get("ids", [])))
        st, model = call("POST", "/v1/hands/panda/train", {})
        print("train:", st, model.get("version"))
        size = [0.045, 0.035, 0.07]
        pts = box_cloud(size, 1200, rng)
        half = [s / 2 - 0.004 for s in size]
        for label, obj in [("without support", {"points": pts}),
                           ("with support", {"points": pts, "support": {"plane": [0, 0, 1, 0]}})]:
          t0 = time.time()
          st, plan = call("POST", "/v1/hands/panda/grasps", {"object": obj, "top_k": 3})
          ms = (time.time() - t0) * 1e3
          grasps = plan.get("grasps", []) if st == 200 else []
          print(f"plan {label}: {st} in {ms:.0f} ms, {len(grasps)} grasps", "" if st == 200 else plan)
          for g in grasps:
              bx = boxes(g["configuration"])
              lowest = min(p[2] for c in bx for p in c)
              hits = [name for name, c in zip(["palm", "left", "right"], bx) if overlaps(c, half)]
              print(f"  grasp: lowest body point z = {lowest * 1e3:.1f} mm (table at 0), "
                    f"boxes in the object shrunk by 4 mm: {hits or 'none'}")
    finally:
        server.terminate()


main()

"""A ROS 2 client that is not photonav's: plain eclipse-zenoh plus rosbags' CDR.

It speaks rmw_zenoh's wire format by hand, as written in rmw_zenoh's design notes:
data on `<domain>/<topic>/<type>/<type hash>`, graph entities as liveliness tokens
`@ros2_lv/<domain>/<zid>/<nid>/<eid>/<kind>/<enclave>/<ns>/<node>/<topic>/<type>/<hash>/<qos>`
(`/` in names written `%`), CDR payloads, and an attachment of sequence number (i64),
source timestamp (i64, ns) and a 16-byte publisher gid (zenoh-ext serialisation: the
array's length as a LEB128 varint first).

Usage: python ros_client.py ENDPOINT DOMAIN SECONDS
Prints one JSON object with what it saw and did.
"""

import json
import math
import os
import struct
import sys
import time

import zenoh
from rosbags.typesys import Stores, get_typestore


def main():
    endpoint, domain, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    ts = get_typestore(Stores.ROS2_JAZZY)
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    out = {}
    with zenoh.open(conf) as session:
        # 1. A LaserScan from /scan, decoded by rosbags.
        sub = session.declare_subscriber(f"{domain}/scan/**")
        sample = sub.recv()
        out["scan_key"] = str(sample.key_expr)
        att = sample.attachment.to_bytes() if sample.attachment is not None else b""
        out["scan_attachment_len"] = len(att)
        if len(att) == 33:
            seq, stamp_ns, n = struct.unpack("<qqB", att[:17])
            out["scan_attachment"] = {"seq": seq, "stamp_ns": stamp_ns, "gid_len": n}
        scan = ts.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/LaserScan")
        out["scan"] = {
            "frame_id": scan.header.frame_id,
            "angle_min": float(scan.angle_min),
            "angle_max": float(scan.angle_max),
            "angle_increment": float(scan.angle_increment),
            "range_min": float(scan.range_min),
            "range_max": float(scan.range_max),
            "n": int(len(scan.ranges)),
            "in_limits": bool(
                all(scan.range_min <= r <= scan.range_max for r in scan.ranges)
            ),
            "min_range": float(min(scan.ranges)) if len(scan.ranges) else math.nan,
        }
        sub.undeclare()

        # 2. The /cmd_vel subscriber, found through its liveliness token.
        token = None
        for reply in session.liveliness().get(f"@ros2_lv/{domain}/**", timeout=5.0):
            key = str(reply.ok.key_expr) if reply.ok is not None else ""
            parts = key.split("/")
            if len(parts) >= 13 and parts[5] == "MS" and parts[9] == "%cmd_vel":
                token = parts
                break
        if token is None:
            print(json.dumps(out))
            sys.exit("no liveliness token of a /cmd_vel subscriber")
        type_name, type_hash = token[10], token[11]
        out["cmd_vel_token"] = "/".join(token)
        out["cmd_vel_node"] = token[8]

        # 3. Twists on its key expression, with an rmw_zenoh attachment.
        key = f"{domain}/cmd_vel/{type_name}/{type_hash}"
        out["cmd_vel_key"] = key
        Twist = ts.types["geometry_msgs/msg/Twist"]
        Vector3 = ts.types["geometry_msgs/msg/Vector3"]
        msg = Twist(linear=Vector3(x=0.5, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.3))
        payload = bytes(ts.serialize_cdr(msg, "geometry_msgs/msg/Twist"))
        pub = session.declare_publisher(key)
        gid = os.urandom(16)
        sent = 0
        end = time.time() + seconds
        while time.time() < end:
            att = struct.pack("<qqB", sent, time.time_ns(), 16) + gid
            pub.put(payload, attachment=att)
            sent += 1
            time.sleep(0.05)
        out["twists_sent"] = sent
        pub.undeclare()
    print(json.dumps(out))


if __name__ == "__main__":
    main()

"""Talks to `khepera ros2` through Eclipse Cyclone DDS (not our code) and prints one JSON object.

    interop.py robot NS      subscribe NS/odom, ps0, scan, joint_states; drive with NS/cmd_vel;
                             check the watchdog stops the robot
    interop.py fleet N1 N2.. drive each robot in turn; every odom must move only when its own
                             cmd_vel is published
    interop.py mcap FILE     decode every message of an MCAP file with mcap-ros2-support
    interop.py cmd NS V W S  publish NS/cmd_vel (V m/s, W rad/s) for S seconds, then exit

The domain is ROS_DOMAIN_ID's. Exit status 0 with the JSON on stdout; any failure raises."""

import json
import math
import os
import sys
import time

from cyclonedds.util import duration

from ros2_types import JointState, LaserScan, Odometry, Range, Twist, Vector3


def dds():
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.core import Policy, Qos
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    return DomainParticipant(domain), Policy, Qos, DataWriter, DataReader, Topic


def cdr1(Policy):
    # Plain CDR (XCDR1), what ROS 2 middlewares and RustDDS use.
    return Policy.DataRepresentation(use_cdrv0_representation=True)


class Node:
    def __init__(self):
        self.dp, self.Policy, self.Qos, self.DataWriter, self.DataReader, self.Topic = dds()

    def reader(self, name, cls, reliable):
        P = self.Policy
        rel = P.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)) if reliable else P.Reliability.BestEffort
        qos = self.Qos(rel, P.History.KeepLast(50), cdr1(P))
        return self.DataReader(self.dp, self.Topic(self.dp, "rt" + name, cls), qos=qos)

    def writer(self, name, cls, reliable=True):
        P = self.Policy
        rel = P.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)) if reliable else P.Reliability.BestEffort
        qos = self.Qos(rel, P.History.KeepLast(10), cdr1(P))
        return self.DataWriter(self.dp, self.Topic(self.dp, "rt" + name, cls), qos=qos)


def twist(v, w):
    return Twist(linear=Vector3(v, 0.0, 0.0), angular=Vector3(0.0, 0.0, w))


def stamp(h):
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def wait_for(reader, seconds, what):
    end = time.time() + seconds
    while time.time() < end:
        got = reader.take(N=100)
        if got:
            return got
        time.sleep(0.02)
    raise SystemExit(f"no {what} within {seconds} s")


def drive_for(writer, odom, v, w, seconds, rate=20.0):
    """Publishes (v, w) at `rate` for `seconds`; returns the odometry samples seen meanwhile,
    each as (receive time, message), and the publish time of the first command."""
    samples = []
    first = time.time()
    end = first + seconds
    while time.time() < end:
        writer.write(twist(v, w))
        t_next = time.time() + 1.0 / rate
        while time.time() < t_next:
            for m in odom.take(N=100):
                samples.append((time.time(), m))
            time.sleep(0.005)
    return first, samples


def collect(odom, seconds):
    samples = []
    end = time.time() + seconds
    while time.time() < end:
        for m in odom.take(N=100):
            samples.append((time.time(), m))
        time.sleep(0.005)
    return samples


def robot(ns):
    n = Node()
    odom = n.reader(f"/{ns}/odom", Odometry, reliable=True)
    ps0 = n.reader(f"/{ns}/ps0", Range, reliable=False)
    scan = n.reader(f"/{ns}/scan", LaserScan, reliable=False)
    joints = n.reader(f"/{ns}/joint_states", JointState, reliable=True)
    cmd = n.writer(f"/{ns}/cmd_vel", Twist)

    first_odom = wait_for(odom, 15, "odom")[-1]
    r = wait_for(ps0, 10, "ps0")[-1]
    s = wait_for(scan, 10, "scan")[-1]
    j = wait_for(joints, 10, "joint_states")[-1]

    # Idle: rate and age of odom.
    idle = collect(odom, 2.0)
    ages = [rx - stamp(m.header) for rx, m in idle]
    start_x = idle[-1][1].pose.pose.position.x if idle else first_odom.pose.pose.position.x

    # Drive forward at 0.05 m/s for 2 s: odom must move forward and report the speed.
    t0, moving = drive_for(cmd, odom, 0.05, 0.0, 2.0)
    motion = next((rx for rx, m in moving if m.twist.twist.linear.x > 0.02), None)
    after = moving[-1][1] if moving else None
    # Stop publishing: the watchdog must stop the wheels within 0.5 s (+ a cycle).
    t_stop = time.time()
    coast = collect(odom, 1.5)
    stopped_at = next((rx for rx, m in coast if abs(m.twist.twist.linear.x) < 1e-6), None)
    final = coast[-1][1] if coast else after
    joints_after = joints.take(N=100)
    cov = first_odom.pose.covariance
    print(json.dumps({
        "odom_frame": first_odom.header.frame_id,
        "odom_child": first_odom.child_frame_id,
        "idle_odom_hz": len(idle) / 2.0,
        "odom_age_ms_median": 1000 * sorted(ages)[len(ages) // 2] if ages else None,
        "odom_age_ms_max": 1000 * max(ages) if ages else None,
        "cov_symmetric": all(abs(cov[i * 6 + k] - cov[k * 6 + i]) < 1e-12 for i in range(6) for k in range(6)),
        "cov_yaw_var": cov[35],
        "ps0_frame": r.header.frame_id,
        "ps0_radiation_type": r.radiation_type,
        "ps0_range": r.range,
        "ps0_max_range": r.max_range,
        "scan_frame": s.header.frame_id,
        "scan_bins": len(s.ranges),
        "scan_increment": s.angle_increment,
        "joint_names": list(j.name),
        "joint_positions_after": list(joints_after[-1].position) if joints_after else None,
        "cmd_to_motion_ms": 1000 * (motion - t0) if motion else None,
        "moved_x": (after.pose.pose.position.x - start_x) if after else None,
        "moving_speed": after.twist.twist.linear.x if after else None,
        "watchdog_stop_ms": 1000 * (stopped_at - t_stop) if stopped_at else None,
        "final_speed": final.twist.twist.linear.x if final else None,
        "coast_x": (final.pose.pose.position.x - after.pose.pose.position.x) if final and after else None,
    }))


def fleet(names):
    n = Node()
    odoms = {ns: n.reader(f"/{ns}/odom", Odometry, reliable=False) for ns in names}
    # Every other robot's cmd_vel writer is best effort: both kinds must be accepted.
    cmds = {ns: n.writer(f"/{ns}/cmd_vel", Twist, reliable=(i % 2 == 0)) for i, ns in enumerate(names)}
    for ns in names:
        wait_for(odoms[ns], 15, f"{ns}/odom")

    def positions():
        out = {}
        for ns in names:
            samples = collect(odoms[ns], 0.3)
            if not samples:
                raise SystemExit(f"{ns}/odom went silent")
            p = samples[-1][1].pose.pose.position
            out[ns] = (p.x, p.y)
        return out

    moves = {}
    for ns in names:
        before = positions()
        end = time.time() + 1.5
        while time.time() < end:
            cmds[ns].write(twist(0.06, 0.0))
            time.sleep(0.05)
        time.sleep(0.8)  # watchdog stop
        after = positions()
        moves[ns] = {o: math.hypot(after[o][0] - before[o][0], after[o][1] - before[o][1]) for o in names}
    print(json.dumps({"moves": moves}))


def read_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts = {}
    schemas = {}
    first = {}
    last_map = None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        profile = reader.get_header().profile
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            schemas[channel.topic] = [schema.name, schema.encoding, channel.message_encoding]
            if channel.topic not in first:
                first[channel.topic] = decoded
            if channel.topic.endswith("/map"):
                last_map = decoded
    odom = next((v for k, v in first.items() if k.endswith("/odom")), None)
    scan = next((v for k, v in first.items() if k.endswith("/scan")), None)
    print(json.dumps({
        "profile": profile,
        "counts": counts,
        "schemas": schemas,
        "odom_child": odom.child_frame_id if odom else None,
        "odom_cov_len": len(odom.pose.covariance) if odom else None,
        "scan_bins": len(scan.ranges) if scan else None,
        "map": {
            "frame": last_map.header.frame_id,
            "resolution": last_map.info.resolution,
            "width": last_map.info.width,
            "height": last_map.info.height,
            "cells": len(last_map.data),
            "occupied": sum(1 for v in last_map.data if v > 65),
            "free": sum(1 for v in last_map.data if 0 <= v < 20),
            "unknown": sum(1 for v in last_map.data if v == -1),
        } if last_map else None,
    }))


def command(ns, v, w, seconds):
    n = Node()
    odom = n.reader(f"/{ns}/odom", Odometry, reliable=False)
    cmd = n.writer(f"/{ns}/cmd_vel", Twist)
    wait_for(odom, 15, "odom")
    _, samples = drive_for(cmd, odom, float(v), float(w), float(seconds))
    print(json.dumps({"last_speed": samples[-1][1].twist.twist.linear.x if samples else None}))


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    {
        "robot": lambda: robot(args[0]),
        "fleet": lambda: fleet(args),
        "mcap": lambda: read_mcap(args[0]),
        "cmd": lambda: command(*args),
    }[cmd]()

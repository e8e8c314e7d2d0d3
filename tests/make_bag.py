#!/usr/bin/python3
"""Writes a ROS 1 bag from a P4D episode, for the tests of `p4d import rosbag` (tests/rosbag_test.sh).

Layouts: realsense-ros (NS/color/image_raw[/compressed], NS/aligned_depth_to_color/image_raw[/compressedDepth] or,
with --unaligned, NS/depth/image_rect_raw from a depth camera BASELINE metres to the colour camera's right, with
/tf_static) and RealSense Viewer (/device_0/sensor_S/STREAM_0/...; always unaligned, extrinsics on .../tf/0).
Header stamps: 1.7e9 s + the episode's timestamps.txt. Needs Debian's python3-rosbag, python3-sensor-msgs,
python3-tf2-msgs, python3-pil and numpy.
"""
import argparse
import io
import os
import struct
import sys

import numpy as np
import yaml
from PIL import Image as PilImage

import genpy
import rosbag
from geometry_msgs.msg import Transform, TransformStamped
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState
from std_msgs.msg import Float32
from tf2_msgs.msg import TFMessage

EPOCH_S = 1700000000
# compressed_depth_image_transport's 32FC1 quantisation: q = A / depth + B (depth_quantization 100, depth_max 10 m).
QUANT_A = 100.0 * 101.0
QUANT_B = 1.0 - QUANT_A / 10.0


def stamp(seconds):
    return genpy.Time(EPOCH_S + int(seconds), int(round((seconds % 1) * 1e9)))


def image_files(folder):
    names = sorted(n for n in os.listdir(folder) if n.endswith((".png", ".jpg")))
    return [(int(os.path.splitext(n)[0]), os.path.join(folder, n)) for n in names]


def quaternion(rotation):
    """(x, y, z, w) of a rotation matrix."""
    m = rotation
    w = np.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return x, y, z, w


def transform(matrix):
    t = Transform()
    t.translation.x, t.translation.y, t.translation.z = matrix[:3, 3]
    t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w = quaternion(matrix[:3, :3])
    return t


def camera_info(camera, frame_id, when):
    info = CameraInfo()
    info.header.stamp, info.header.frame_id = when, frame_id
    info.width, info.height = camera["width"], camera["height"]
    info.K = [camera["fx"], 0, camera["cx"], 0, camera["fy"], camera["cy"], 0, 0, 1]
    info.distortion_model = "plumb_bob"
    info.D = list(camera.get("distortion", [0, 0, 0, 0, 0]))
    return info


def warp_depth(depth_m, camera, depth_from_colour):
    """The depth image a camera at depth_from_colour (same intrinsics) sees: points splatted, nearest wins."""
    h, w = depth_m.shape
    v, u = np.nonzero(depth_m > 0)
    z = depth_m[v, u]
    points = np.stack([(u - camera["cx"]) / camera["fx"] * z, (v - camera["cy"]) / camera["fy"] * z, z], 1)
    points = points @ depth_from_colour[:3, :3].T + depth_from_colour[:3, 3]
    pu = np.rint(camera["fx"] * points[:, 0] / points[:, 2] + camera["cx"]).astype(int)
    pv = np.rint(camera["fy"] * points[:, 1] / points[:, 2] + camera["cy"]).astype(int)
    inside = (points[:, 2] > 0) & (pu >= 0) & (pu < w) & (pv >= 0) & (pv < h)
    out = np.full((h, w), np.inf)
    np.minimum.at(out, (pv[inside], pu[inside]), points[inside, 2])
    out[np.isinf(out)] = 0
    return out


def colour_message(path, kind, when, frame_id):
    if kind in ("jpeg", "png"):
        message = CompressedImage()
        message.header.stamp, message.header.frame_id = when, frame_id
        if kind == "jpeg" and path.endswith(".jpg"):
            message.data = open(path, "rb").read()
        else:
            buffer = io.BytesIO()
            PilImage.open(path).convert("RGB").save(buffer, "JPEG" if kind == "jpeg" else "PNG", quality=95)
            message.data = buffer.getvalue()
        message.format = "rgb8; " + kind + " compressed bgr8"
        return message
    rgb = np.asarray(PilImage.open(path).convert("RGB"))
    message = Image()
    message.header.stamp, message.header.frame_id = when, frame_id
    message.height, message.width = rgb.shape[:2]
    message.encoding = "bgr8" if kind == "bgr" else "rgb8"
    pixels = rgb[:, :, ::-1] if kind == "bgr" else rgb
    message.step = message.width * 3 + 4  # padded rows
    message.data = np.pad(pixels.reshape(message.height, -1), ((0, 0), (0, 4))).tobytes()
    return message


def depth_message(depth_m, kind, when, frame_id, encoding=None):
    h, w = depth_m.shape
    if kind in ("cd16", "cd32"):
        message = CompressedImage()
        message.header.stamp, message.header.frame_id = when, frame_id
        if kind == "cd16":
            values, a, b, fmt = np.rint(depth_m * 1000).astype(np.uint16), 0.0, 0.0, "16UC1; compressedDepth png"
        else:
            with np.errstate(divide="ignore"):
                q = np.where(depth_m > 0, QUANT_A / depth_m + QUANT_B, 0)
            values, a, b, fmt = np.rint(q).astype(np.uint16), QUANT_A, QUANT_B, "32FC1; compressedDepth png"
        buffer = io.BytesIO()
        PilImage.fromarray(values.astype(np.uint16)).save(buffer, "PNG")
        message.format = encoding or fmt
        message.data = struct.pack("<iff", 0, a, b) + buffer.getvalue()
        return message
    message = Image()
    message.header.stamp, message.header.frame_id = when, frame_id
    message.height, message.width = h, w
    if kind == "m":
        message.encoding, message.step = "32FC1", 4 * w
        message.data = depth_m.astype("<f4").tobytes()
    else:  # 16-bit in kind's unit: "mm" or "units" (the episode's own, for the Viewer's Depth Units)
        message.encoding, message.step = "16UC1" if kind == "mm" else "mono16", 2 * w
        message.data = np.rint(depth_m / (0.001 if kind == "mm" else UNIT)).astype("<u2").tobytes()
    if encoding:
        message.encoding = encoding
    return message


def main():
    global UNIT
    p = argparse.ArgumentParser()
    p.add_argument("episode")
    p.add_argument("bag")
    p.add_argument("--layout", choices=["realsense-ros", "viewer"], default="realsense-ros")
    p.add_argument("--colour", choices=["raw", "bgr", "jpeg", "png"], default="raw")
    p.add_argument("--depth", choices=["mm", "m", "cd16", "cd32", "units"], default="mm")
    p.add_argument("--cameras", type=int, default=0, help="the first N cameras (0 = all)")
    p.add_argument("--unaligned", type=float, default=0, help="depth camera baseline, metres (0 = aligned depth)")
    p.add_argument("--depth-offset-ms", type=float, default=0, help="depth stamps later than colour by this")
    p.add_argument("--drop-depth", type=int, action="append", default=[], help="leave out this frame's depth")
    p.add_argument("--omit", action="append", default=[], help="leave out this topic (bad-input cases)")
    p.add_argument("--depth-encoding", help="write this depth encoding / format string (bad-input cases)")
    p.add_argument("--no-tf", action="store_true")
    args = p.parse_args()

    rig = yaml.safe_load(open(os.path.join(args.episode, "rig.yaml")))
    cameras = rig["cameras"][: args.cameras or None]
    UNIT = cameras[0]["depth_scale_m"]
    times = {}
    for line in open(os.path.join(args.episode, "timestamps.txt")):
        if line.strip() and not line.startswith("#"):
            frame, seconds = line.split()
            times[int(frame)] = float(seconds)
    bag = rosbag.Bag(args.bag, "w")
    write = lambda topic, message, when: topic in args.omit or bag.write(topic, message, t=when)
    start = stamp(times[min(times)])
    tf = TFMessage()
    depth_from_colour = np.eye(4)
    depth_from_colour[0, 3] = -args.unaligned  # the depth camera sits +baseline along the colour camera's x
    for camera in cameras:
        ns = "/" + camera["name"]
        world_from_camera = np.array(camera["world_from_camera"], dtype=float).reshape(4, 4)
        for parent, child, matrix in [("world", camera["name"] + "_color_optical_frame", world_from_camera),
                                      (camera["name"] + "_color_optical_frame", camera["name"] + "_depth_optical_frame",
                                       np.linalg.inv(depth_from_colour))]:
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = start, parent, child
            t.transform = transform(matrix)
            tf.transforms.append(t)
    if not args.no_tf and args.layout == "realsense-ros":
        write("/tf_static", tf, start)
    for camera in cameras:
        name, ns = camera["name"], "/" + camera["name"]
        colour_frame, depth_frame = name + "_color_optical_frame", name + "_depth_optical_frame"
        if args.layout == "viewer":
            colour_topic, colour_info = "/device_0/sensor_1/Color_0/image/data", "/device_0/sensor_1/Color_0/info/camera_info"
            depth_topic, depth_info = "/device_0/sensor_0/Depth_0/image/data", "/device_0/sensor_0/Depth_0/info/camera_info"
            write("/device_0/sensor_0/Depth_0/tf/0", transform(np.eye(4)), start)
            write("/device_0/sensor_1/Color_0/tf/0", transform(np.linalg.inv(depth_from_colour)), start)
            write("/device_0/sensor_0/option/Depth_Units/value", Float32(UNIT), start)
        else:
            colour_topic = ns + "/color/image_raw" + {"jpeg": "/compressed", "png": "/compressed"}.get(args.colour, "")
            colour_info = ns + "/color/camera_info"
            base = ns + ("/depth/image_rect_raw" if args.unaligned else "/aligned_depth_to_color/image_raw")
            depth_topic = base + ("/compressedDepth" if args.depth.startswith("cd") else "")
            depth_info = ns + ("/depth/camera_info" if args.unaligned else "/aligned_depth_to_color/camera_info")
        write(colour_info, camera_info(camera, colour_frame, start), start)
        write(depth_info, camera_info(camera, depth_frame if args.unaligned or args.layout == "viewer" else colour_frame, start), start)
        rgb = dict(image_files(os.path.join(args.episode, name, "rgb")))
        for frame, path in image_files(os.path.join(args.episode, name, "depth")):
            when = stamp(times[frame])
            write(colour_topic, colour_message(rgb[frame], args.colour, when, colour_frame), when)
            if frame in args.drop_depth:
                continue
            depth_m = np.asarray(PilImage.open(path), dtype=np.float64) * camera["depth_scale_m"]
            if args.unaligned:
                depth_m = warp_depth(depth_m, camera, depth_from_colour)
            depth_when = stamp(times[frame] + args.depth_offset_ms / 1000)
            write(depth_topic, depth_message(depth_m, args.depth, depth_when, depth_frame, args.depth_encoding), depth_when)
    proprio = os.path.join(args.episode, "proprio.csv")
    if os.path.exists(proprio):
        names = None
        for line in open(proprio):
            if line.startswith("# frame,"):
                names = [n.strip() for n in line[len("# frame,"):].split(",")]
            elif line.strip() and not line.startswith("#"):
                values = [float(v) for v in line.split(",")]
                message = JointState()
                message.header.stamp = stamp(times[int(values[0])] + 0.004)
                message.name, message.position = names, values[1:]
                write("/joint_states", message, message.header.stamp)
    bag.close()


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Writes the small crafted ULog files of the fuzzing corpus (run from tests/sysid/fuzz_corpus/).

Each file exercises part of the specification: every message type, version-0 headers,
appended data after a cut message, narrow timestamps, nested and padded formats, a file
cut inside a message, and a corrupt message followed by a sync message."""
import struct

MAGIC = b'ULog\x01\x12\x35'
SYNC = bytes([0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12])


def msg(t, payload):
    return struct.pack('<HB', len(payload), ord(t)) + payload


def header(version=1, start=1000000):
    return MAGIC + bytes([version]) + struct.pack('<Q', start)


def flags(compat=0, incompat=0, offsets=(0, 0, 0)):
    return msg('B', bytes([compat] + [0] * 7 + [incompat] + [0] * 7) + struct.pack('<3Q', *offsets))


def info(key, value):
    return msg('I', bytes([len(key)]) + key.encode() + value)


def param(key, value):
    return msg('P', bytes([len(key)]) + key.encode() + value)


def sub(multi, msg_id, name):
    return msg('A', struct.pack('<BH', multi, msg_id) + name.encode())


def data(msg_id, payload):
    return msg('D', struct.pack('<H', msg_id) + payload)


def imu(t, base, pad=True):
    b = struct.pack('<Q', t) + struct.pack('<12f', *[base + i for i in range(12)]) + b'\x07'
    return b + (b'\0\0\0' if pad else b'')


DEFS = (info('char[3] sys_name', b'PX4') + info('uint32_t ver_sw_release', struct.pack('<I', 0x010402ff))
        + msg('F', b'imu:uint64_t timestamp;float[3] gyro;vec3 acc;vec3[2] arr;uint8_t flag;uint8_t[3] _padding0;')
        + msg('F', b'vec3:float x;float y;float z;')
        + msg('M', b'\x00\x0cchar[5] boothello') + msg('M', b'\x01\x0cchar[6] boot world')
        + param('float MPC_THR_HOVER', struct.pack('<f', 0.5)) + param('int32_t SYS_AUTOSTART', struct.pack('<i', 10020))
        + msg('Q', b'\x03' + bytes([19]) + b'float MPC_THR_HOVER' + struct.pack('<f', 0.4)))

files = {}
body = (sub(0, 0, 'imu') + sub(1, 1, 'imu') + data(0, imu(2000000, 1, False)) + data(1, imu(2000500, 100))
        + msg('L', b'3' + struct.pack('<Q', 2000600) + b'[sensors] no barometer') + msg('S', SYNC)
        + data(0, imu(2001000, 2)) + msg('C', b'6' + struct.pack('<HQ', 42, 2001100) + b'[logger] tagged')
        + msg('O', struct.pack('<H', 62)) + param('float MPC_THR_HOVER', struct.pack('<f', 0.45))
        + msg('R', struct.pack('<H', 1)) + data(0, imu(2002000, 3, False)))
files['all_messages.ulg'] = header() + flags(compat=1) + DEFS + body
files['version0.ulg'] = header(0) + DEFS + sub(0, 0, 'imu') + data(0, imu(1500000, 1))
files['truncated.ulg'] = files['all_messages.ulg'][:-20]
cut = header() + flags() + DEFS + sub(0, 0, 'imu') + data(0, imu(2000000, 1)) + data(0, imu(2001000, 9))[:30]
off = len(cut)
files['appended.ulg'] = (header() + flags(incompat=1, offsets=(off, 0, 0)) + cut[16 + 43:]
                         + data(0, imu(2002000, 3)))
narrow = (msg('F', b't16:uint16_t timestamp;float v;') + msg('F', b't8:uint8_t timestamp;float v;')
          + sub(0, 0, 't16') + sub(0, 1, 't8'))
for t in (65000, 65500, 200, 900):
    narrow += data(0, struct.pack('<Hf', t, 1.0))
for t in (250, 5):
    narrow += data(1, struct.pack('<Bf', t, 1.0))
files['narrow_timestamps.ulg'] = header() + flags() + narrow
files['corrupt_then_sync.ulg'] = (header() + flags() + DEFS + sub(0, 0, 'imu') + data(7, imu(1, 1))
                                  + msg('S', SYNC) + data(0, imu(2, 2)))
files['unknown_incompat.ulg'] = header() + flags(incompat=2) + DEFS
files['nested_deep.ulg'] = (header() + flags() + msg('F', b'a:uint64_t timestamp;b[2] x;') + msg('F', b'b:c[3] y;')
                            + msg('F', b'c:uint8_t z;uint8_t[1] _padding0;') + sub(0, 0, 'a')
                            + data(0, struct.pack('<Q', 5) + bytes(12)))
for name, content in files.items():
    with open(name, 'wb') as f:
        f.write(content)

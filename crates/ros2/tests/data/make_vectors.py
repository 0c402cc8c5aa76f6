"""Generate /tmp/ros2spec/vectors.json using rosbags' CDR serializer (Stores.ROS2_JAZZY),
cross-checked against an independent hand-written XCDR1 little-endian encoder below."""
import json, struct, sys
import numpy as np
from rosbags.typesys import Stores, get_typestore
sys.path.insert(0, '/tmp/ros2spec/tools')
from rihs01 import rihs01 as my_rihs01

ts = get_typestore(Stores.ROS2_JAZZY)
Time = ts.types['builtin_interfaces/msg/Time']
Header = ts.types['std_msgs/msg/Header']
JointState = ts.types['sensor_msgs/msg/JointState']
Dim = ts.types['std_msgs/msg/MultiArrayDimension']
Layout = ts.types['std_msgs/msg/MultiArrayLayout']
F64MA = ts.types['std_msgs/msg/Float64MultiArray']

# ---------- independent encoder (XCDR1 / plain CDR, little endian) ----------
class W:
    def __init__(s): s.b = bytearray(b'\x00\x01\x00\x00')  # CDR_LE encapsulation, options 0
    def align(s, n):
        pos = len(s.b) - 4                                      # alignment relative to after header
        s.b += b'\x00' * ((-pos) % n)
    def u32(s, v): s.align(4); s.b += struct.pack('<I', v)
    def i32(s, v): s.align(4); s.b += struct.pack('<i', v)
    def f64(s, v): s.align(8); s.b += struct.pack('<d', v)
    def string(s, v):
        e = v.encode('utf-8') + b'\x00'; s.u32(len(e)); s.b += e
    def seq_f64(s, vs):
        s.u32(len(vs))
        for v in vs: s.f64(v)
    def seq_str(s, vs):
        s.u32(len(vs))
        for v in vs: s.string(v)

def my_joint_state(sec, nsec, frame, names, pos, vel, eff):
    w = W(); w.i32(sec); w.u32(nsec); w.string(frame)
    w.seq_str(names); w.seq_f64(pos); w.seq_f64(vel); w.seq_f64(eff)
    return bytes(w.b)

def my_f64ma(dims, off, data):
    w = W(); w.u32(len(dims))
    for (l, sz, st) in dims: w.string(l); w.u32(sz); w.u32(st)
    w.u32(off); w.seq_f64(data)
    return bytes(w.b)

def js(sec, nsec, frame, names, pos, vel, eff):
    return JointState(header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=frame), name=list(names),
                      position=np.array(pos, dtype=np.float64), velocity=np.array(vel, dtype=np.float64),
                      effort=np.array(eff, dtype=np.float64))

def fma(dims, off, data):
    return F64MA(layout=Layout(dim=[Dim(label=l, size=sz, stride=st) for (l, sz, st) in dims], data_offset=off),
                 data=np.array(data, dtype=np.float64))

cases = []
def add_js(cid, desc, sec, nsec, frame, names, pos, vel, eff):
    ros = bytes(ts.serialize_cdr(js(sec, nsec, frame, names, pos, vel, eff), 'sensor_msgs/msg/JointState'))
    mine = my_joint_state(sec, nsec, frame, names, pos, vel, eff)
    assert ros == mine, (cid, ros.hex(), mine.hex())
    back = ts.deserialize_cdr(ros, 'sensor_msgs/msg/JointState')
    assert list(back.name) == list(names)
    cases.append(dict(id=cid, type='sensor_msgs/msg/JointState', description=desc,
        input=dict(header=dict(stamp=dict(sec=sec, nanosec=nsec), frame_id=frame), name=list(names),
                   position=list(pos), velocity=list(vel), effort=list(eff)),
        f64_bits_hex=dict(position=[struct.pack('<d', v).hex() for v in pos],
                          velocity=[struct.pack('<d', v).hex() for v in vel],
                          effort=[struct.pack('<d', v).hex() for v in eff]),
        cdr_len=len(ros), cdr_hex=ros.hex()))

def add_fma(cid, desc, dims, off, data):
    ros = bytes(ts.serialize_cdr(fma(dims, off, data), 'std_msgs/msg/Float64MultiArray'))
    mine = my_f64ma(dims, off, data)
    assert ros == mine, (cid, ros.hex(), mine.hex())
    cases.append(dict(id=cid, type='std_msgs/msg/Float64MultiArray', description=desc,
        input=dict(layout=dict(dim=[dict(label=l, size=sz, stride=st) for (l, sz, st) in dims], data_offset=off),
                   data=list(data)),
        f64_bits_hex=dict(data=[struct.pack('<d', v).hex() for v in data]),
        cdr_len=len(ros), cdr_hex=ros.hex()))

add_js('a', 'two joints, empty frame_id', 12, 345000000, '', ['joint1', 'joint2'], [0.5, -1.25], [0.1, 0.2], [3.0, -4.5])
add_js('b', 'all sequences empty, frame_id "base"', 0, 0, 'base', [], [], [], [])
n7 = [f'iiwa_joint_{i}' for i in range(1, 8)]
# values computed in IEEE double exactly as Python evaluates i*0.1, -i*0.01, i*1.5
add_js('c', '7 iiwa joints; position=i*0.1, velocity=-i*0.01, effort=i*1.5 (Python float arithmetic), i=1..7',
       1, 1, 'world', n7, [i * 0.1 for i in range(1, 8)], [-i * 0.01 for i in range(1, 8)], [i * 1.5 for i in range(1, 8)])
add_fma('d', 'no dims, data [1.0,-2.0]', [], 0, [1.0, -2.0])
add_fma('e', 'one dim {joints,3,3}, data [0.25,0.5,0.75]', [('joints', 3, 3)], 0, [0.25, 0.5, 0.75])
add_fma('f', 'empty dims, empty data', [], 0, [])

# ---------- attachment (rmw_zenoh >= PR #601: Jazzy 0.2.4+, Humble 0.1.2+, Kilted, Rolling 0.6.0+) ----------
seq, tstamp, gid = 1, 1700000000123456789, bytes(range(1, 17))
att = struct.pack('<q', seq) + struct.pack('<q', tstamp) + bytes([16]) + gid   # LEB128(16) == 0x10
# legacy (zenoh 1.x, before PR #601: Jazzy <= 0.2.3, Humble 0.1.0/0.1.1, Rolling 0.3..0.5)
def zstr(s):
    b = s.encode(); assert len(b) < 128; return bytes([len(b)]) + b
legacy = (zstr('sequence_number') + struct.pack('<q', seq) + zstr('source_timestamp') + struct.pack('<q', tstamp)
          + zstr('source_gid') + bytes([16]) + gid)

verified = {}
try:
    import zenoh
    from zenoh.ext import z_serialize, Int64, UInt8
    verified['z_serialize((Int64,Int64,list[UInt8]))'] = z_serialize((Int64(seq), Int64(tstamp), [UInt8(x) for x in gid])).to_bytes().hex()
    verified['z_serialize((Int64,Int64,bytes))'] = z_serialize((Int64(seq), Int64(tstamp), gid)).to_bytes().hex()
    verified['legacy_keyed_z_serialize'] = z_serialize(('sequence_number', Int64(seq), 'source_timestamp', Int64(tstamp), 'source_gid', gid)).to_bytes().hex()
    import importlib.metadata as md
    verified['eclipse_zenoh_version'] = md.version('eclipse-zenoh')
    verified['matches_hand_encoding'] = (verified['z_serialize((Int64,Int64,list[UInt8]))'] == att.hex()
        and verified['legacy_keyed_z_serialize'] == legacy.hex())
except Exception as e:
    verified['error'] = repr(e)

out = dict(
  generator='rosbags %s, typestore Stores.ROS2_JAZZY, Typestore.serialize_cdr; cross-checked byte-for-byte with the hand-written encoder in tools/make_vectors.py' % __import__('importlib.metadata').metadata.version('rosbags'),
  cdr_notes='XCDR1 (plain CDR) little-endian: 4-byte encapsulation header 00 01 00 00; alignment of primitives to their size, measured from the first byte AFTER the header; string = u32 length incl. NUL, bytes, NUL; sequence = u32 count then elements; no trailing padding is added by rosbags (Fast-CDR get_serialized_data_length() also adds none).',
  type_hashes={t: ts.hash_rihs01(t) for t in ['sensor_msgs/msg/JointState','std_msgs/msg/Float64MultiArray','std_msgs/msg/Header','builtin_interfaces/msg/Time','std_msgs/msg/MultiArrayLayout','std_msgs/msg/MultiArrayDimension','std_msgs/msg/String']},
  type_hashes_independent_reimpl={t: my_rihs01(t) for t in ['sensor_msgs/msg/JointState','std_msgs/msg/Float64MultiArray','std_msgs/msg/Header','builtin_interfaces/msg/Time','std_msgs/msg/MultiArrayLayout','std_msgs/msg/MultiArrayDimension','std_msgs/msg/String']},
  cases=cases,
  attachment=dict(
    input=dict(sequence_number=seq, source_timestamp_ns=tstamp, source_gid_hex=gid.hex()),
    layout='i64 LE sequence_number | i64 LE source_timestamp | LEB128 length (0x10) | 16 gid bytes  (33 bytes total)',
    hex=att.hex(), length=len(att),
    zenoh_ext_check=verified,
    legacy_pre_pr601=dict(layout='LEB128 len|"sequence_number"|i64|LEB128 len|"source_timestamp"|i64|LEB128 len|"source_gid"|LEB128 16|16 bytes (77 bytes)',
                          hex=legacy.hex(), length=len(legacy))),
)
assert out['type_hashes'] == out['type_hashes_independent_reimpl']
json.dump(out, open('/tmp/ros2spec/vectors.json', 'w'), indent=2)
print(json.dumps(out['attachment'], indent=1))
for c in cases: print(c['id'], c['cdr_len'], c['cdr_hex'])

# ---------- liveliness / key-expression examples (tools/tokens.py) ----------
import tokens as T
ZID = '1234567890abcdef1234567890abcdef'   # placeholder: use str(session.zid()) of YOUR session
JS = 'sensor_msgs::msg::dds_::JointState_'; H = my_rihs01('sensor_msgs/msg/JointState')
ex = dict(zid_placeholder=ZID,
  data_key=T.topic_key(0, '/joint_states', JS, H),
  node_token=T.token(0, ZID, 0, 0, 'NN', '/', '/', 'shri_plant'),
  pub_token_default_qos=T.token(0, ZID, 0, 1, 'MP', '/', '/', 'shri_plant', '/joint_states', JS, H, T.qos(depth=10)),
  pub_token_sensor_data_qos=T.token(0, ZID, 0, 1, 'MP', '/', '/', 'shri_plant', '/joint_states', JS, H, T.qos(reliability=2, depth=5)),
  qos_strings={'default(reliable,volatile,keep_last,10)': T.qos_to_keyexpr(T.qos(depth=10)),
               'sensor_data(best_effort,volatile,keep_last,5)': T.qos_to_keyexpr(T.qos(reliability=2, depth=5)),
               'rmw_zenoh default (depth 42)': T.qos_to_keyexpr(T.qos()),
               'transient_local,reliable,keep_last,1': T.qos_to_keyexpr(T.qos(durability=1, depth=1))})
for k in ['node_token', 'pub_token_default_qos', 'pub_token_sensor_data_qos']:
    ex[k + '_gid_hex'] = T.gid(ex[k]).hex()
out['liveliness_examples'] = ex
json.dump(out, open('/tmp/ros2spec/vectors.json', 'w'), indent=2)

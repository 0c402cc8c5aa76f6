"""Independent re-implementation of REP-2016 RIHS01 type hashing (no rosbags).

Hash input = json.dumps({"type_description": TD, "referenced_type_descriptions": [TD...sorted by type_name]},
                        separators=(', ', ': '), sort_keys=False, ensure_ascii=True)
TD  = {"type_name": "pkg/msg/Name", "fields": [FIELD...]}     (declaration order)
FIELD = {"name": n, "type": {"type_id": id, "capacity": c, "string_capacity": sc, "nested_type_name": nt}}
(default_value is stripped before hashing).  RIHS01_ + sha256 hex.
"""
import hashlib, json

# type_description_interfaces/msg/FieldType constants
T = dict(nested=1, int8=2, uint8=3, int16=4, uint16=5, int32=6, uint32=7, int64=8, uint64=9,
         float32=10, float64=11, long_double=12, char=13, wchar=14, bool=15, byte=16,
         string=17, wstring=18, fixed_string=19, fixed_wstring=20, bounded_string=21, bounded_wstring=22)
ARRAY, BOUNDED_SEQ, UNBOUNDED_SEQ = 48, 96, 144

def f(name, base, seq=False, nested=""):
    tid = T[base] + (UNBOUNDED_SEQ if seq else 0)
    return {"name": name, "type": {"type_id": tid, "capacity": 0, "string_capacity": 0,
                                    "nested_type_name": nested}}

DEFS = {
 "builtin_interfaces/msg/Time": [f("sec", "int32"), f("nanosec", "uint32")],
 "std_msgs/msg/Header": [f("stamp", "nested", nested="builtin_interfaces/msg/Time"), f("frame_id", "string")],
 "std_msgs/msg/String": [f("data", "string")],
 "sensor_msgs/msg/JointState": [f("header", "nested", nested="std_msgs/msg/Header"),
                                f("name", "string", seq=True), f("position", "float64", seq=True),
                                f("velocity", "float64", seq=True), f("effort", "float64", seq=True)],
 "std_msgs/msg/MultiArrayDimension": [f("label", "string"), f("size", "uint32"), f("stride", "uint32")],
 "std_msgs/msg/MultiArrayLayout": [f("dim", "nested", seq=True, nested="std_msgs/msg/MultiArrayDimension"),
                                   f("data_offset", "uint32")],
 "std_msgs/msg/Float64MultiArray": [f("layout", "nested", nested="std_msgs/msg/MultiArrayLayout"),
                                    f("data", "float64", seq=True)],
}

def deps(name, acc=None):
    acc = set() if acc is None else acc
    for fld in DEFS[name]:
        nt = fld["type"]["nested_type_name"]
        if nt and nt not in acc:
            acc.add(nt); deps(nt, acc)
    return acc

def hashable(name):
    td = {"type_name": name, "fields": DEFS[name]}
    refs = [{"type_name": d, "fields": DEFS[d]} for d in sorted(deps(name))]
    return json.dumps({"type_description": td, "referenced_type_descriptions": refs},
                      skipkeys=False, ensure_ascii=True, check_circular=True, allow_nan=False,
                      indent=None, sort_keys=False, separators=(', ', ': '))

def rihs01(name):
    return "RIHS01_" + hashlib.sha256(hashable(name).encode("utf-8")).hexdigest()

if __name__ == "__main__":
    import sys
    for n in DEFS:
        print(n, rihs01(n))
    if len(sys.argv) > 1:
        print(hashable(sys.argv[1]))

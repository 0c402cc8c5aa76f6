"""Build rmw_zenoh liveliness tokens / topic keys / GIDs exactly like liveliness_utils.cpp."""
import xxhash, sys, json
sys.path.insert(0, '/tmp/ros2spec/tools')
from rihs01 import rihs01

INF = (9223372036, 854775807)   # RMW_DURATION_INFINITE
DEFAULT = dict(reliability=1, durability=2, history=1, depth=42, deadline=INF, lifespan=INF,
               liveliness=1, lease=INF)   # rmw_zenoh QoS::default_qos() (qos.cpp)

def qos_to_keyexpr(q):
    d = DEFAULT; g = lambda k: '' if q[k] == d[k] else str(q[k])
    def dur(k): return ('' if q[k][0] == d[k][0] else str(q[k][0])) + ',' + ('' if q[k][1] == d[k][1] else str(q[k][1]))
    return (g('reliability') + ':' + g('durability') + ':' + g('history') + ',' + g('depth') + ':' +
            dur('deadline') + ':' + dur('lifespan') + ':' + g('liveliness') + ',' + dur('lease'))

def qos(**kw):
    q = dict(DEFAULT); q.update(kw); return q

def mangle(s): return s.replace('/', '%')

def token(domain, zid, nid, eid, kind, enclave, ns, node, topic=None, typ=None, thash=None, q=None):
    parts = ['@ros2_lv', str(domain), zid, str(nid), str(eid), kind, mangle(enclave), mangle(ns), mangle(node)]
    if topic is not None:
        parts += [mangle(topic), mangle(typ), mangle(thash), qos_to_keyexpr(q)]
    return '/'.join(parts)

def gid(token_str):
    return xxhash.xxh3_128_intdigest(token_str.encode()).to_bytes(16, 'little')

def topic_key(domain, fqn, typ, thash):
    return f"{domain}/{fqn.strip('/')}/{typ}/{thash}"

if __name__ == '__main__':
    ZID = '1234567890abcdef1234567890abcdef'
    JS = 'sensor_msgs::msg::dds_::JointState_'
    H = rihs01('sensor_msgs/msg/JointState')
    out = {}
    out['node_token'] = token(0, ZID, 0, 0, 'NN', '/', '/', 'shri_plant')
    out['pub_token_default_qos'] = token(0, ZID, 0, 1, 'MP', '/', '/', 'shri_plant', '/joint_states', JS, H, qos(depth=10))
    out['pub_token_sensor_data_qos'] = token(0, ZID, 0, 1, 'MP', '/', '/', 'shri_plant', '/joint_states', JS, H, qos(reliability=2, depth=5))
    out['sub_token_default_qos_ns_robot1'] = token(0, ZID, 0, 2, 'MS', '/', '/robot1', 'shri_plant', '/robot1/joint_commands',
                                                   'std_msgs::msg::dds_::Float64MultiArray_', rihs01('std_msgs/msg/Float64MultiArray'), qos(depth=10))
    out['data_key_joint_states'] = topic_key(0, '/joint_states', JS, H)
    out['data_key_ns_robot1'] = topic_key(0, '/robot1/joint_commands', 'std_msgs::msg::dds_::Float64MultiArray_', rihs01('std_msgs/msg/Float64MultiArray'))
    for k in ['node_token', 'pub_token_default_qos', 'pub_token_sensor_data_qos', 'sub_token_default_qos_ns_robot1']:
        out[k + '_gid_hex'] = gid(out[k]).hex()
    # checks against public examples
    assert qos_to_keyexpr(qos(depth=10)) == '::,10:,:,:,,'
    assert qos_to_keyexpr(qos(depth=7)) == '::,7:,:,:,,'
    assert qos_to_keyexpr(qos(durability=1, depth=1000, lifespan=(10, 0))) == ':1:,1000:,:10,0:,,'  # /rosout, issue #643
    assert qos_to_keyexpr(qos(depth=1000)) == '::,1000:,:,:,,'                                       # /parameter_events
    print(json.dumps(out, indent=1))

// A ground station written with node-mavlink: uploads a mission of N items to a
// `capsule vehicle` over UDP, reads it back and compares item by item.
//   node gcs.js PORT N [PASSPHRASE]
// With a passphrase every frame is signed (the vehicle must have the same key).
// Every wait is bounded: 0.2 s a try, 50 tries an item. Prints "N passed, N failed".
'use strict';
const dgram = require('dgram');
const { PassThrough } = require('stream');
const {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature,
  minimal, common,
} = require('node-mavlink');

const port = Number(process.argv[2]);
const count = Number(process.argv[3] || 100);
const passphrase = process.argv[4];
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const key = passphrase ? MavLinkPacketSignature.key(passphrase) : null;
const protocol = new MavLinkProtocolV2(250, 190, key ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
const socket = dgram.createSocket('udp4');
const input = new PassThrough();
const reader = input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser());
socket.on('message', (m) => input.write(m));

let seq = 0, stamp = Date.now();
function send(msg) {
  let frame = protocol.serialize(msg, seq++ & 255);
  if (key) frame = protocol.sign(frame, 2, key, stamp++);
  socket.send(frame, port, '127.0.0.1');
}
const queue = [];
let waiter = null;
reader.on('data', (p) => {
  const clazz = REGISTRY[p.header.msgid];
  if (!clazz) return;
  const m = p.protocol.data(p.payload, clazz);
  m._name = clazz.MSG_NAME;
  if (waiter) { const w = waiter; waiter = null; w(m); } else queue.push(m);
});
function next(timeoutMs) {
  if (queue.length) return Promise.resolve(queue.shift());
  return new Promise((resolve) => {
    const t = setTimeout(() => { waiter = null; resolve(null); }, timeoutMs);
    waiter = (m) => { clearTimeout(t); resolve(m); };
  });
}
// Sends `msg` and waits for a message that `accept` takes, retrying.
async function exchange(msg, accept) {
  for (let attempt = 0; attempt < 50; attempt++) {
    if (msg) send(msg);
    const end = Date.now() + 200;
    while (Date.now() < end) {
      const m = await next(end - Date.now());
      if (m && accept(m)) return m;
    }
  }
  return null;
}

function item(i) {
  const it = new common.MissionItemInt();
  it.targetSystem = 1; it.targetComponent = 1; it.seq = i;
  it.frame = common.MavFrame.LOCAL_NED; it.command = common.MavCmd.NAV_WAYPOINT;
  it.current = i === 0 ? 1 : 0; it.autocontinue = 1;
  it.param1 = Math.fround(0.02 * i); it.param2 = 3; it.param3 = Math.fround(17.5 + 0.01 * i);
  it.param4 = Math.fround(-0.001 * i);
  it.x = 1000 * i; it.y = -37 * i; it.z = Math.fround(-1.2 - 0.001 * i);
  return it;
}

(async () => {
  let passed = 0, failed = 0;
  const check = (ok, what) => { if (ok) passed++; else { failed++; console.log('FAIL: ' + what); } };
  // Upload.
  const c = new common.MissionCount();
  c.targetSystem = 1; c.targetComponent = 1; c.count = count;
  let m = await exchange(c, (x) => x._name === 'MISSION_REQUEST_INT' || x._name === 'MISSION_ACK');
  while (m && m._name === 'MISSION_REQUEST_INT') {
    const s = m.seq;
    m = await exchange(item(s), (x) => (x._name === 'MISSION_REQUEST_INT' && x.seq !== s) || x._name === 'MISSION_ACK');
  }
  check(m && m._name === 'MISSION_ACK' && m.type === 0, 'upload acknowledged: ' + (m && m._name) + ' ' + (m && m.type));
  // Read back.
  const list = new common.MissionRequestList();
  list.targetSystem = 1; list.targetComponent = 1;
  const cnt = await exchange(list, (x) => x._name === 'MISSION_COUNT');
  check(cnt && cnt.count === count, `vehicle holds ${cnt && cnt.count} items, sent ${count}`);
  let same = 0;
  for (let i = 0; cnt && i < cnt.count; i++) {
    const r = new common.MissionRequestInt();
    r.targetSystem = 1; r.targetComponent = 1; r.seq = i;
    const got = await exchange(r, (x) => x._name === 'MISSION_ITEM_INT' && x.seq === i);
    const want = item(i);
    const ok = got && ['seq', 'frame', 'command', 'current', 'autocontinue', 'param1', 'param2',
      'param3', 'param4', 'x', 'y', 'z'].every((k) => got[k] === want[k]);
    if (ok) same++; else check(false, `item ${i} differs`);
  }
  check(same === count, `${same} of ${count} items read back identical`);
  const ack = new common.MissionAck();
  ack.targetSystem = 1; ack.targetComponent = 1; ack.type = 0;
  send(ack);
  console.log(`gcs${key ? ' (signed)' : ''}: ${passed} passed, ${failed} failed`);
  console.log(`${passed} passed, ${failed} failed`);
  socket.close();
  process.exit(failed === 0 ? 0 : 1);
})();

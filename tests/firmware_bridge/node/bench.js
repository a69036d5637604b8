// node-mavlink's encode+decode throughput on the same messages as bench/bridge_bench:
// every message capsule speaks, filled as firmware_bridge_interop_tool fills them.
//   node bench.js INTEROP_TOOL SECONDS
// Prints one JSON line: {"frames_per_s": ...}.
'use strict';
const { execFileSync } = require('child_process');
const { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common } = require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const samples = execFileSync(process.argv[2], ['encode']).toString().trim().split('\n').map((l) => JSON.parse(l));
const seconds = Number(process.argv[3] || 2);
const messages = samples.map((s) => {
  const clazz = REGISTRY[s.id];
  const m = new clazz();
  for (const f of clazz.FIELDS) {
    const v = s.fields[f.source];
    m[f.name] = /int64_t/.test(f.type) ? BigInt(v) : v;
  }
  return m;
});
const protocol = new MavLinkProtocolV2(42, 17);

// One round: encode every message, split and parse the bytes, decode every payload.
function round(seq) {
  return new Promise((resolve) => {
    const frames = messages.map((m, i) => protocol.serialize(m, (seq + i) & 255));
    const splitter = new MavLinkPacketSplitter();
    const parser = splitter.pipe(new MavLinkPacketParser());
    let n = 0;
    parser.on('data', (p) => { p.protocol.data(p.payload, REGISTRY[p.header.msgid]); n++; });
    parser.on('end', () => resolve(n));
    splitter.end(Buffer.concat(frames));
  });
}

(async () => {
  let frames = 0, seq = 0;
  const start = process.hrtime.bigint();
  let elapsed = 0;
  while (elapsed < seconds) {
    for (let k = 0; k < 50; k++) frames += await round(seq++);
    elapsed = Number(process.hrtime.bigint() - start) / 1e9;
  }
  console.log(JSON.stringify({ frames_per_s: frames / elapsed, frames, seconds: elapsed }));
})();

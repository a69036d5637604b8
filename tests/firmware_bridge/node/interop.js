// Interoperability of capsule's MAVLink codec with node-mavlink (an independent
// implementation), both ways, for every message capsule speaks, signed and unsigned,
// truncated ("sparse" samples) or not ("full").
//   node interop.js INTEROP_TOOL
// Exit 0 when every check passed; prints "N passed, N failed".
'use strict';
const { execFileSync } = require('child_process');
const { Readable } = require('stream');
const {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature,
  minimal, common,
} = require('node-mavlink');

const tool = process.argv[2];
const PASSPHRASE = 'capsule interop key';
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
let passed = 0, failed = 0;
function check(ok, what) {
  if (ok) { passed++; } else { failed++; console.log('FAIL: ' + what); }
}

function nodeValue(field, json) {
  if (field.type === 'char[]') return json;
  if (/int64_t/.test(field.type)) return BigInt(json);
  return json;
}
function same(field, a, b) {
  if (field.type === 'char[]') return String(a).replace(/\0+$/, '') === String(b).replace(/\0+$/, '');
  if (/int64_t/.test(field.type)) return BigInt(a) === BigInt(b);
  if (field.length > 0 && field.type !== 'char[]') {
    return a.length === b.length && a.every((v, i) => Math.fround(v) === Math.fround(b[i]));
  }
  if (field.type === 'float') return Math.fround(a) === Math.fround(b);
  return Number(a) === Number(b);
}

function parseFrames(buffer) {
  return new Promise((resolve) => {
    const packets = [];
    const splitter = new MavLinkPacketSplitter();
    const parser = splitter.pipe(new MavLinkPacketParser());
    parser.on('data', (p) => packets.push(p));
    parser.on('end', () => resolve({ packets, invalid: splitter.invalidPackages }));
    Readable.from([buffer]).pipe(splitter);
  });
}

async function capsuleToNode(signed) {
  const args = signed ? ['encode', PASSPHRASE] : ['encode'];
  const samples = execFileSync(tool, args).toString().trim().split('\n').map((l) => JSON.parse(l));
  const bytes = Buffer.concat(samples.map((s) => Buffer.from(s.hex, 'hex')));
  const { packets, invalid } = await parseFrames(bytes);
  const tag = signed ? 'signed' : 'unsigned';
  check(packets.length === samples.length, `${tag}: node parsed ${packets.length} of ${samples.length} capsule frames (${invalid} invalid)`);
  const key = MavLinkPacketSignature.key(PASSPHRASE);
  packets.forEach((p, i) => {
    const s = samples[i];
    const clazz = REGISTRY[p.header.msgid];
    check(clazz && clazz.MSG_NAME === s.name, `${tag}: frame ${i} is ${s.name}, node says ${clazz && clazz.MSG_NAME}`);
    if (!clazz) return;
    check(p.header.payloadLength === s.payload_length, `${tag} ${s.name}: payload length`);
    if (signed) check(p.signature && p.signature.matches(key), `${tag} ${s.name}: signature verifies in node-mavlink`);
    const data = p.protocol.data(p.payload, clazz);
    for (const f of clazz.FIELDS) {
      check(same(f, data[f.name], nodeValue(f, s.fields[f.source])),
        `${tag} ${s.name}${s.sparse ? ' (sparse)' : ''}.${f.source}: node ${data[f.name]} vs capsule ${s.fields[f.source]}`);
    }
  });
  return samples;
}

function nodeToCapsule(samples, signed) {
  const tag = signed ? 'signed' : 'unsigned';
  const key = MavLinkPacketSignature.key(PASSPHRASE);
  const protocol = new MavLinkProtocolV2(42, 17, signed ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
  const t0 = Date.now();
  const lines = samples.map((s, i) => {
    const clazz = REGISTRY[s.id];
    const msg = new clazz();
    for (const f of clazz.FIELDS) msg[f.name] = nodeValue(f, s.fields[f.source]);
    let frame = protocol.serialize(msg, s.seq);
    if (signed) {
      frame = protocol.sign(frame, 7, key, t0 + i);  // timestamps must increase
    } else {
      // Same values, same header: the same bytes as capsule's encoder (node truncates an
      // all-zero payload to nothing, capsule keeps the first byte as the spec says).
      check(frame.toString('hex') === s.hex, `${tag} ${s.name}${s.sparse ? ' (sparse)' : ''}: node bytes ${frame.toString('hex')} vs capsule ${s.hex}`);
    }
    return frame.toString('hex');
  });
  const args = signed ? ['decode', PASSPHRASE] : ['decode'];
  const out = execFileSync(tool, args, { input: lines.join('\n') + '\n' }).toString().trim().split('\n').map((l) => JSON.parse(l));
  const stats = out.pop();
  check(out.length === samples.length, `${tag}: capsule accepted ${out.length} of ${samples.length} node frames (${stats.stats})`);
  out.forEach((d, i) => {
    const s = samples[i];
    check(d.name === s.name, `${tag}: node frame ${i} decoded as ${d.name}, sent ${s.name}`);
    check(d.signed === signed, `${tag} ${s.name}: signed flag`);
    const clazz = REGISTRY[s.id];
    for (const f of clazz.FIELDS) {
      check(same(f, d.fields[f.source], s.fields[f.source]),
        `${tag} ${s.name}${s.sparse ? ' (sparse)' : ''}.${f.source}: capsule ${d.fields[f.source]} vs node ${s.fields[f.source]}`);
    }
  });
  if (signed) {
    // Forged: the same frames signed with another key are all refused.
    const other = MavLinkPacketSignature.key('not the key');
    const forged = samples.map((s, i) => {
      const clazz = REGISTRY[s.id];
      const msg = new clazz();
      for (const f of clazz.FIELDS) msg[f.name] = nodeValue(f, s.fields[f.source]);
      return protocol.sign(protocol.serialize(msg, s.seq), 7, other, t0 + 1000 + i).toString('hex');
    });
    const res = execFileSync(tool, args, { input: forged.join('\n') + '\n' }).toString().trim().split('\n').map((l) => JSON.parse(l));
    const st = res.pop();
    check(res.length === 0 && st.bad_signatures === samples.length, `forged: capsule accepted ${res.length}, refused ${st.bad_signatures}`);
  }
}

(async () => {
  for (const signed of [false, true]) {
    const samples = await capsuleToNode(signed);
    check(samples.some((s) => s.sparse) && samples.length === 36, `${samples.length} samples (18 messages, full and sparse)`);
    nodeToCapsule(samples, signed);
  }
  console.log(`interop: ${passed} passed, ${failed} failed`);
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
})().catch((e) => { console.log('FAIL: ' + e.stack); process.exit(1); });

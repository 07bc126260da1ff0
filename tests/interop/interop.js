// node-mavlink <-> ugv-firmware over loopback UDP.
//   unsigned: node decodes HEARTBEAT and telemetry; an arm COMMAND_LONG from
//             node is acknowledged (our decoder reads node's frames).
//   signed:   the firmware runs with --signing-key and --require-signing; node
//             checks the telemetry's signatures, its unsigned and forged arm
//             commands get no answer, a correctly signed one is acknowledged.
// Usage: node interop.js unsigned|signed <ugv-firmware> <work dir>
'use strict';
const dgram = require('dgram');
const fs = require('fs');
const path = require('path');
const { spawn } = require('child_process');
const crypto = require('crypto');
const {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} = require('node-mavlink');

const [mode, firmware, work] = process.argv.slice(2);
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const KEY = crypto.createHash('sha256').update('ugv interop test key').digest();
const WRONG_KEY = crypto.createHash('sha256').update('not the key').digest();

function fail(msg) {
  console.error('FAIL: ' + msg);
  process.exitCode = 1;
  throw new Error(msg);
}

async function main() {
  fs.rmSync(work, { recursive: true, force: true });
  fs.mkdirSync(work, { recursive: true });
  // A stored calibration, so that arming is allowed.
  fs.writeFileSync(path.join(work, 'mag_calibration.json'), JSON.stringify({
    hard_iron_ut: [11.0, -7.0], soft_iron_correction: [0.91178, -0.070137, -0.070137, 1.102152], field_ut: 22.955,
  }));
  const node = dgram.createSocket('udp4');
  await new Promise((resolve) => node.bind(0, '127.0.0.1', resolve));
  const nodePort = node.address().port;
  const probe = dgram.createSocket('udp4');
  await new Promise((resolve) => probe.bind(0, '127.0.0.1', resolve));
  const fwPort = probe.address().port;  // a free port for the firmware
  probe.close();

  const args = ['--udp-local', `127.0.0.1:${fwPort}`, '--udp-remote', `127.0.0.1:${nodePort}`,
    '--storage', work, '--shell-port', '-1', '--no-terminal'];
  if (mode === 'signed') {
    fs.writeFileSync(path.join(work, 'key.hex'), KEY.toString('hex') + '\n');
    args.push('--signing-key', path.join(work, 'key.hex'), '--require-signing');
  }
  const fw = spawn(firmware, args, { stdio: ['ignore', 'inherit', 'inherit'] });
  const exited = new Promise((resolve) => fw.on('exit', resolve));

  const seen = {};
  const acks = [];
  let badSignatures = 0;
  const splitter = new MavLinkPacketSplitter();
  const parser = splitter.pipe(new MavLinkPacketParser());
  parser.on('data', (packet) => {
    if (mode === 'signed') {
      if (!packet.signature || !packet.signature.matches(KEY)) { badSignatures++; return; }
    }
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    seen[clazz.MSG_NAME] = data;
    if (clazz.MSG_NAME === 'COMMAND_ACK') acks.push(data);
  });
  node.on('message', (buf) => splitter.write(buf));

  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  async function waitFor(pred, ms, what) {
    const end = Date.now() + ms;
    while (Date.now() < end) {
      if (pred()) return;
      await sleep(10);
    }
    fail(`timed out waiting for ${what}`);
  }

  let seq = 0;
  let signTimeMs = Date.now();
  function send(msg, { sign = false, key = KEY } = {}) {
    const proto = new MavLinkProtocolV2(255, 190, sign ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
    let buf = proto.serialize(msg, seq++ & 0xff);
    if (sign) {
      signTimeMs = Math.max(signTimeMs + 1, Date.now());  // strictly increasing timestamps
      buf = proto.sign(buf, 1, key, signTimeMs);
    }
    node.send(buf, fwPort, '127.0.0.1');
  }
  function armCommand() {
    const c = new common.CommandLong();
    c.targetSystem = 1;
    c.targetComponent = 1;
    c.command = 400;  // MAV_CMD_COMPONENT_ARM_DISARM
    c._param1 = 1;
    return c;
  }
  function heartbeat() {
    const hb = new minimal.Heartbeat();
    hb.type = 18;       // MAV_TYPE_ONBOARD_CONTROLLER
    hb.autopilot = 8;   // MAV_AUTOPILOT_INVALID
    hb.mavlinkVersion = 3;
    return hb;
  }

  try {
    await waitFor(() => seen.HEARTBEAT && seen.SYS_STATUS && seen.HIGHRES_IMU && seen.SERVO_OUTPUT_RAW &&
      seen.WHEEL_DISTANCE, 5000, 'HEARTBEAT, SYS_STATUS, HIGHRES_IMU, SERVO_OUTPUT_RAW, WHEEL_DISTANCE');
    const hb = seen.HEARTBEAT;
    if (hb.type !== 10) fail(`HEARTBEAT.type ${hb.type}, expected 10 (MAV_TYPE_GROUND_ROVER)`);
    if (hb.mavlinkVersion !== 3) fail(`HEARTBEAT.mavlink_version ${hb.mavlinkVersion}`);
    if (hb.baseMode & 128) fail('armed before any command');
    if (Math.abs(seen.HIGHRES_IMU.zacc - 9.81) > 0.5) fail(`HIGHRES_IMU.zacc ${seen.HIGHRES_IMU.zacc}`);
    if (typeof seen.HIGHRES_IMU.timeUsec !== 'bigint') fail('time_usec should decode as BigInt');
    if (seen.WHEEL_DISTANCE.count !== 2) fail(`WHEEL_DISTANCE.count ${seen.WHEEL_DISTANCE.count}`);
    if (seen.SERVO_OUTPUT_RAW.servo1Raw !== 20000) fail(`SERVO_OUTPUT_RAW.servo1_raw ${seen.SERVO_OUTPUT_RAW.servo1Raw} (20000 = PWM 0)`);
    console.log(`decoded from the firmware: ${Object.keys(seen).sort().join(', ')}`);

    if (mode === 'signed') {
      if (badSignatures > 0) fail(`${badSignatures} telemetry frames without a valid signature`);
      send(heartbeat());
      send(armCommand());
      send(armCommand(), { sign: true, key: WRONG_KEY });
      await sleep(800);
      if (acks.length > 0) fail('an unsigned or forged command was answered');
      console.log('unsigned and forged arm commands: no answer (dropped)');
      send(armCommand(), { sign: true });
    } else {
      send(heartbeat());
      send(armCommand());
    }
    await waitFor(() => acks.length > 0, 2000, 'COMMAND_ACK');
    const ack = acks[0];
    if (ack.command !== 400) fail(`COMMAND_ACK.command ${ack.command}`);
    if (ack.result !== 0) fail(`COMMAND_ACK.result ${ack.result}, expected 0 (MAV_RESULT_ACCEPTED)`);
    await waitFor(() => seen.HEARTBEAT && (seen.HEARTBEAT.baseMode & 128), 2500, 'armed HEARTBEAT');
    console.log(`COMMAND_ACK for arm: accepted; HEARTBEAT shows armed (${mode})`);
  } finally {
    fw.kill('SIGTERM');
    const code = await exited;
    node.close();
    if (code !== 0) fail(`ugv-firmware exited with ${code}`);
  }
  if (process.exitCode !== 1) console.log(`PASS interop ${mode}`);
}

main().catch((e) => { console.error(e.message); process.exitCode = 1; });

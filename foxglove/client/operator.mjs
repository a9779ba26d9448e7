// Drive wbrd_foxglove through Foxglove's own WebSocket protocol client (@foxglove/ws-protocol,
// FoxgloveClient; subprotocol foxglove.sdk.v1, what the foxglove-sdk server speaks).
//
//   node foxglove/client/operator.mjs ws://127.0.0.1:8765 STEP...
//
// Steps, in order:
//   call:OP            call the advertised service /wbrd/operator/OP (estop, reset, arm, start,
//                      stop) with the request {} and wait for its response (or failure)
//   params             getParameters (all) and wait for the values
//   set:NAME=VALUE     setParameters (VALUE parsed as JSON, else a string) and wait for the
//                      answer (the server refuses: read-only, with a status message)
//   wait:LABEL         print {"waiting": LABEL} and wait for a line on standard input
// Connects, waits for the server's services, runs the steps, and prints one JSON line:
// {"server": {...}, "services": [names], "steps": [...], "statuses": [...]} (each step with
// "ms": from its request to its answer, as this client saw it); exit 0 when
// every step got an answer (a refused operation is an answer: its "success" is false),
// 1 on a time-out or a lost connection, 2 on bad arguments.
import { createInterface } from "node:readline";

import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const STEP_TIMEOUT_MS = Number(process.env.WBRD_FOXGLOVE_STEP_TIMEOUT_MS ?? 15000);
const NAMESPACE = "/wbrd";

const [url, ...steps] = process.argv.slice(2);
if (!url || !/^wss?:\/\//.test(url) || steps.some((s) => !/^(call:\w+|params|set:[^=]+=.*|wait:.*)$/.test(s))) {
  console.error("usage: node operator.mjs ws://HOST:PORT [call:OP|params|set:NAME=VALUE|wait:LABEL]...");
  process.exit(2);
}

const out = { url, server: null, services: [], steps: [], statuses: [] };
const decoder = new TextDecoder();
const encoder = new TextEncoder();
const services = new Map(); // name -> service
const pending = new Map(); // key -> resolve
let servicesSeen;
const servicesReady = new Promise((resolve) => (servicesSeen = resolve));

function finish(code, error) {
  if (error) out.error = error;
  console.log(JSON.stringify(out));
  client.close();
  process.exit(code);
}

function answer(key) {
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      pending.delete(key);
      reject(new Error(`${key}: no answer within ${STEP_TIMEOUT_MS} ms`));
    }, STEP_TIMEOUT_MS);
    pending.set(key, (value) => {
      clearTimeout(timer);
      pending.delete(key);
      resolve(value);
    });
  });
}

const stdinLines = createInterface({ input: process.stdin })[Symbol.asyncIterator]();

const client = new FoxgloveClient({ ws: new WebSocket(url, ["foxglove.sdk.v1"]) });
client.on("error", (err) => finish(1, `connection: ${err.message ?? err}`));
client.on("close", () => finish(1, "connection closed by the server"));
client.on("serverInfo", (info) => {
  out.server = { name: info.name, capabilities: info.capabilities, supportedEncodings: info.supportedEncodings };
});
client.on("status", (s) => out.statuses.push({ level: s.level, message: s.message }));
client.on("advertiseServices", (list) => {
  for (const s of list) services.set(s.name, s);
  out.services = [...services.keys()].sort();
  if ([...services.keys()].some((n) => n.startsWith(`${NAMESPACE}/operator/`))) servicesSeen();
});
client.on("serviceCallResponse", (r) => pending.get(`call#${r.callId}`)?.({ data: decoder.decode(r.data) }));
client.on("serviceCallFailure", (f) => pending.get(`call#${f.callId}`)?.({ failure: f.message }));
client.on("parameterValues", (p) => pending.get(`params#${p.id}`)?.(p.parameters));

let callId = 0;
async function run(step) {
  if (step.startsWith("call:")) {
    const name = `${NAMESPACE}/operator/${step.slice(5)}`;
    const service = services.get(name);
    if (!service) return { step, error: `service ${name} is not advertised` };
    const id = ++callId;
    const got = answer(`call#${id}`);
    client.sendServiceCallRequest({ serviceId: service.id, callId: id, encoding: "json", data: encoder.encode("{}") });
    const r = await got;
    return r.failure !== undefined ? { step, failure: r.failure } : { step, response: JSON.parse(r.data) };
  }
  if (step === "params") {
    const got = answer("params#get");
    client.getParameters([], "get");
    return { step, parameters: Object.fromEntries((await got).map((p) => [p.name, p.value])) };
  }
  if (step.startsWith("set:")) {
    const [name, ...rest] = step.slice(4).split("=");
    let value = rest.join("=");
    try {
      value = JSON.parse(value);
    } catch {
      // a plain string
    }
    const got = answer("params#set");
    client.setParameters([{ name, value }], "set");
    return { step, parameters: Object.fromEntries((await got).map((p) => [p.name, p.value])) };
  }
  // wait:LABEL
  console.log(JSON.stringify({ waiting: step.slice(5) }));
  await stdinLines.next();
  return { step };
}

client.on("open", async () => {
  try {
    await Promise.race([
      servicesReady,
      new Promise((_, reject) =>
        setTimeout(() => reject(new Error(`no ${NAMESPACE}/operator/ services within ${STEP_TIMEOUT_MS} ms`)), STEP_TIMEOUT_MS),
      ),
    ]);
    for (const step of steps) {
      const t0 = performance.now();
      const result = await run(step);
      if (!step.startsWith("wait:")) result.ms = Math.round((performance.now() - t0) * 10) / 10;
      out.steps.push(result);
    }
    finish(out.steps.some((s) => s.error) ? 1 : 0);
  } catch (err) {
    finish(1, err.message);
  }
});

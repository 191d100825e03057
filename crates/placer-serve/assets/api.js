// The JSON API of `placer serve` (docs/serve.md), as promises. A refusal
// rejects with the server's one-line message.

async function call(method, path, body) {
  const init = { method, headers: {} };
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const response = await fetch(path, init);
  const answer = await response.json().catch(() => ({ error: `${response.status} ${response.statusText}` }));
  if (!response.ok) throw new Error(answer.error || `${response.status}`);
  return answer;
}

export const api = {
  info: () => call("GET", "/api/info"),
  scenes: () => call("GET", "/api/scenes"),
  scene: (id) => call("GET", `/api/scenes/${encodeURIComponent(id)}`),
  suggest: (body) => call("POST", "/api/suggest", body),
  exec: (body) => call("POST", "/api/exec", body),
  fit: (body) => call("POST", "/api/fit", body),
  saveAnnotation: (body) => call("POST", "/api/annotations", body),
  annotations: () => call("GET", "/api/annotations"),
  annotation: (id) => call("GET", `/api/annotations/${encodeURIComponent(id)}`),
  next: (body) => call("POST", "/api/next", body),
  place: (body) => call("POST", "/api/place", body),
};

/** A mask of the API ({shape, base64}) as a Uint8Array, C order. */
export function decodeMask(m) {
  const text = atob(m.base64);
  const out = new Uint8Array(text.length);
  for (let n = 0; n < text.length; n++) out[n] = text.charCodeAt(n);
  return out;
}

/** A Uint8Array mask of `grid` in the API's form. */
export function encodeMask(bytes, grid) {
  let text = "";
  const chunk = 0x8000;
  for (let n = 0; n < bytes.length; n += chunk) {
    text += String.fromCharCode.apply(null, bytes.subarray(n, n + chunk));
  }
  return { shape: [4, grid.height, grid.width], base64: btoa(text) };
}

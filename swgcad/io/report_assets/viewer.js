/* swgcad report.html: a small WebGL2 viewer of assembly.glb (embedded base64), no library.
 * Reads the GLB itself (JSON chunk + binary chunk): the meshes circular_spline, wave_generator,
 * flexspline and the flexspline frames (point clouds of the z = 0 end face: outline then bore, one
 * per WG angle in viewer.frames_psi_deg).  The frames share the flexspline's triangulation, so the
 * vertex shader blends two neighbouring frames: the flexspline turns with the WG angle ψ while the
 * cam turns by ψ.  Flat shading from screen-space derivatives; drag to orbit, wheel to zoom. */
(function () {
  "use strict";
  const SW = window.SWGCAD || (window.SWGCAD = {});
  const V = (SW.viewer = { ready: false, frames: 0, psi: 0, drawn: 0, error: null });
  const canvas = document.getElementById("viewer");
  const b64 = (document.getElementById("swgcad-glb") || {}).textContent || "";
  const meta = (SW.data && SW.data.viewer) || null;
  if (!canvas || !b64.trim() || !meta) return;

  function parseGlb(buf) {
    const dv = new DataView(buf);
    if (dv.getUint32(0, true) !== 0x46546c67) throw new Error("not a GLB");
    const jlen = dv.getUint32(12, true);
    const doc = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 20, jlen)));
    const binStart = 20 + jlen + 8;
    function accessor(i) {
      const a = doc.accessors[i], bv = doc.bufferViews[a.bufferView];
      const n = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 }[a.type] * a.count;
      const off = binStart + (bv.byteOffset || 0) + (a.byteOffset || 0);
      const T = { 5126: Float32Array, 5125: Uint32Array, 5123: Uint16Array, 5121: Uint8Array }[a.componentType];
      return new T(buf.slice(off, off + n * T.BYTES_PER_ELEMENT));
    }
    const parts = {};
    for (const node of doc.nodes || []) {
      if (node.mesh === undefined) continue;
      const mesh = doc.meshes[node.mesh], prim = mesh.primitives[0];
      const mat = prim.material !== undefined && doc.materials ? doc.materials[prim.material] : null;
      const colour = mat && mat.pbrMetallicRoughness && mat.pbrMetallicRoughness.baseColorFactor;
      parts[node.name] = { positions: accessor(prim.attributes.POSITION), indices: prim.indices !== undefined ? accessor(prim.indices) : null,
                           mode: prim.mode === undefined ? 4 : prim.mode, colour: colour || [0.7, 0.7, 0.7, 1] };
    }
    return parts;
  }

  // --- 4x4 matrices, column-major
  function mul(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) { let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k]; o[c * 4 + r] = s; }
    return o;
  }
  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
    o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1; o[14] = (2 * far * near) / (near - far);
    return o;
  }
  function lookAt(eye, at, up) {
    const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
    return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
      -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
  }
  function rotZ(t) { const c = Math.cos(t), s = Math.sin(t); return new Float32Array([c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]); }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };

  const VS = `#version 300 es
  in vec3 a0; in vec3 a1; uniform float t; uniform mat4 model, view, proj; out vec3 vPos;
  void main() { vec4 p = view * model * vec4(mix(a0, a1, t), 1.0); vPos = p.xyz; gl_Position = proj * p; }`;
  const FS = `#version 300 es
  precision highp float; in vec3 vPos; uniform vec4 colour; out vec4 outColour;
  void main() {
    vec3 n = normalize(cross(dFdx(vPos), dFdy(vPos)));
    vec3 l = normalize(vec3(0.35, 0.55, 1.0));
    float d = abs(dot(n, l));
    float spec = pow(max(dot(reflect(-l, n), normalize(-vPos)), 0.0), 24.0) * 0.18;
    outColour = vec4(colour.rgb * (0.32 + 0.68 * d) + spec, 1.0);
  }`;

  function start() {
    const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error("WebGL2 is not available in this browser");
    function shader(type, src) {
      const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    }
    const prog = gl.createProgram();
    gl.attachShader(prog, shader(gl.VERTEX_SHADER, VS)); gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, FS));
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
    const loc = { a0: gl.getAttribLocation(prog, "a0"), a1: gl.getAttribLocation(prog, "a1") };
    for (const u of ["t", "model", "view", "proj", "colour"]) loc[u] = gl.getUniformLocation(prog, u);

    const bin = Uint8Array.from(atob(b64.trim()), (c) => c.charCodeAt(0)).buffer;
    const parts = parseGlb(bin);
    const vbo = (data) => { const b = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, b); gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW); return b; };
    const ibo = (data) => { const b = gl.createBuffer(); gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, b); gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, data, gl.STATIC_DRAW); return b; };
    const draw = [];
    for (const name of ["circular_spline", "wave_generator", "flexspline"]) {
      const p = parts[name];
      if (!p) throw new Error(`the GLB has no ${name}`);
      draw.push({ name, vbo: vbo(p.positions), ibo: ibo(p.indices), count: p.indices.length, colour: p.colour });
    }
    // the flexspline frames, lifted to the face width: [outline z=0, outline z=b, bore z=0, bore z=b]
    const n = meta.n_outline, b = meta.face_width_mm, frames = [];
    for (let k = 0; k < meta.frames_psi_deg.length; k++) {
      const pc = parts[`flexspline_frame_${String(k).padStart(2, "0")}`];
      if (!pc) throw new Error(`the GLB has no flexspline frame ${k}`);
      const src = pc.positions, out = new Float32Array(4 * n * 3);
      for (let blk = 0; blk < 4; blk++) {
        const from = blk < 2 ? 0 : n, z = blk % 2 ? b : 0;
        for (let i = 0; i < n; i++) {
          out[(blk * n + i) * 3] = src[(from + i) * 3]; out[(blk * n + i) * 3 + 1] = src[(from + i) * 3 + 1]; out[(blk * n + i) * 3 + 2] = z;
        }
      }
      frames.push(vbo(out));
    }
    V.frames = frames.length;
    const psiList = meta.frames_psi_deg;
    const R = meta.outer_radius_mm;
    const cam = { yaw: -0.5, pitch: 0.85, dist: 3.2 * R, target: [0, 0, b / 2], zone: false };
    const ui = { play: document.getElementById("play"), psi: document.getElementById("psi"), out: document.getElementById("psi-out") };
    let playing = true, psi = 0, last = performance.now();

    function render() {
      const w = canvas.width, h = canvas.height;
      gl.viewport(0, 0, w, h);
      gl.clearColor(0.969, 0.973, 0.98, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      gl.enable(gl.DEPTH_TEST);
      gl.useProgram(prog);
      // in the mesh-zone view the camera turns with the major axis (at ψ, clockwise from +Y)
      const yaw = cam.zone ? cam.yaw - (psi * Math.PI) / 180 : cam.yaw;
      const eye = [cam.target[0] + cam.dist * Math.cos(cam.pitch) * Math.sin(yaw), cam.target[1] - cam.dist * Math.cos(cam.pitch) * Math.cos(yaw), cam.target[2] + cam.dist * Math.sin(cam.pitch)];
      const view = lookAt(eye, cam.target, [0, 0, 1]);
      const proj = perspective(0.6, w / h, cam.dist * 0.02, cam.dist * 4 + 4 * R);
      gl.uniformMatrix4fv(loc.view, false, view); gl.uniformMatrix4fv(loc.proj, false, proj);
      const p = ((psi % 360) + 360) % 360;
      let k = 0;
      while (k < psiList.length - 2 && psiList[k + 1] <= p) k++;
      const t = (p - psiList[k]) / (psiList[k + 1] - psiList[k]);
      for (const d of draw) {
        const isFs = d.name === "flexspline";
        // the cam turns clockwise by ψ (S2: angles clockwise from +Y)
        gl.uniformMatrix4fv(loc.model, false, d.name === "wave_generator" ? rotZ(-(p * Math.PI) / 180) : rotZ(0));
        gl.uniform4fv(loc.colour, d.colour);
        gl.uniform1f(loc.t, isFs ? t : 0);
        gl.bindBuffer(gl.ARRAY_BUFFER, isFs ? frames[k] : d.vbo);
        gl.enableVertexAttribArray(loc.a0); gl.vertexAttribPointer(loc.a0, 3, gl.FLOAT, false, 0, 0);
        gl.bindBuffer(gl.ARRAY_BUFFER, isFs ? frames[k + 1] : d.vbo);
        gl.enableVertexAttribArray(loc.a1); gl.vertexAttribPointer(loc.a1, 3, gl.FLOAT, false, 0, 0);
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, d.ibo);
        gl.drawElements(gl.TRIANGLES, d.count, gl.UNSIGNED_INT, 0);
      }
      V.psi = p; V.frame = k; V.t = t; V.drawn++;
      if (ui.out) ui.out.textContent = p.toFixed(1) + "°";
      if (ui.psi && playing) ui.psi.value = p.toFixed(1);
      const err = gl.getError();
      if (err !== gl.NO_ERROR) throw new Error("WebGL error " + err);
    }
    let dirty = true;  // draw only when something changed: a paused page costs nothing
    function tick(now) {
      if (playing) { psi += ((now - last) / 1000) * 30; dirty = true; }  // 30° of WG angle a second
      last = now;
      if (dirty) { aim(); render(); dirty = false; }
      requestAnimationFrame(tick);
    }
    function aim() {
      if (cam.zone) {  // follow the major axis
        const a = (psi * Math.PI) / 180;
        cam.target = [meta.r2_mm * Math.sin(a), meta.r2_mm * Math.cos(a), b];
      }
    }
    // interaction
    let drag = null;
    canvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; e.preventDefault(); });
    window.addEventListener("mouseup", () => { drag = null; });
    window.addEventListener("mousemove", (e) => {
      if (!drag) return;
      cam.yaw += (e.clientX - drag[0]) * 0.008; cam.pitch = Math.max(-1.5, Math.min(1.5, cam.pitch + (e.clientY - drag[1]) * 0.008));
      drag = [e.clientX, e.clientY];
      dirty = true;
    });
    canvas.addEventListener("wheel", (e) => { cam.dist *= Math.exp(e.deltaY * 0.001); cam.dist = Math.max(0.5, Math.min(20 * R, cam.dist)); dirty = true; e.preventDefault(); }, { passive: false });
    if (ui.play) ui.play.addEventListener("click", () => { playing = !playing; ui.play.textContent = playing ? "pause" : "play"; });
    if (ui.psi) ui.psi.addEventListener("input", () => { playing = false; if (ui.play) ui.play.textContent = "play"; psi = parseFloat(ui.psi.value); dirty = true; });
    const zone = document.getElementById("view-zone"), all = document.getElementById("view-all");
    if (zone) zone.addEventListener("click", () => { cam.zone = true; cam.dist = V.zoneDistance(); cam.pitch = 1.0; cam.yaw = 0.0; dirty = true; });
    if (all) all.addEventListener("click", () => { cam.zone = false; cam.target = [0, 0, b / 2]; cam.dist = 3.2 * R; cam.pitch = 0.85; cam.yaw = -0.5; dirty = true; });
    V.setPsi = (deg) => { playing = false; if (ui.play) ui.play.textContent = "play"; psi = deg; if (ui.psi) ui.psi.value = deg; aim(); render(); };
    V.look = (o) => { Object.assign(cam, o); aim(); render(); };  // {zone, target, dist, pitch, yaw}
    V.zoneDistance = () => 12 * (meta.r2_mm / meta.z_circ) * 6.3;
    V.play = (on) => { playing = on !== false; if (ui.play) ui.play.textContent = playing ? "pause" : "play"; };
    render();
    V.ready = true;
    requestAnimationFrame(tick);
  }
  try { start(); } catch (err) { V.error = String(err && err.message || err); throw err; }
})();

"""Python bindings of vrc, thin over its C API (include/vrc.h): devices (own or on a pyopencl
context), scenes from JSON or numpy meshes, renderers with options by name, batched in-scattering
queries, images as numpy arrays. Every C error is raised as VrcError with the library's message."""
import ctypes
import json
import numbers
import os
import signal

import numpy as np

from . import _capi
from ._capi import COMPONENT_MS, COMPONENT_SS_LIGHTS, COMPONENT_SS_SURFACES, lib

__all__ = ["VrcError", "Device", "Scene", "Renderer", "version", "devices", "integrator_options", "write_image",
           "read_image",
           "COMPONENT_SS_LIGHTS", "COMPONENT_SS_SURFACES", "COMPONENT_MS", "COMPONENT_ALL"]

COMPONENT_ALL = COMPONENT_SS_LIGHTS | COMPONENT_SS_SURFACES | COMPONENT_MS


class VrcError(RuntimeError):
    """A vrc call failed: code (e.g. "INVALID_ARGUMENT", "CANCELLED") and the library's message."""

    def __init__(self, code, message):
        self.code = _capi.ERROR_NAMES.get(code, str(code))
        self.message = message
        super().__init__("%s: %s" % (self.code, message))


def _raise_last(device=None):
    msg = ctypes.c_char_p()
    code = lib.vrcGetError(device, ctypes.byref(msg))
    raise VrcError(code or 1, (msg.value or b"unknown error").decode("utf-8", "replace"))


def _check(code, device=None):
    if code != 0:
        _raise_last(device)


def _handle(h, device=None):
    if not h:
        _raise_last(device)
    return h


def _real(a, name):
    """a as float32, C-contiguous; complex values are refused (numpy would drop their imaginary part
    with only a warning)."""
    if np.iscomplexobj(a):
        raise TypeError("%s must hold real numbers, got %s" % (name, np.asarray(a).dtype))
    return np.ascontiguousarray(a, dtype=np.float32)


def _path(path):
    """A path for the C API: str, bytes or os.PathLike, as the file system's bytes (a bytes path is
    used as it is, not as its repr)."""
    return os.fsencode(path)


def _floats(a, shape_last=None, name="array"):
    """A C-contiguous float32 copy-or-view of a (numpy accepts lists too) and its pointer."""
    arr = _real(a, name)
    if shape_last is not None and (arr.ndim == 0 or arr.shape[-1] != shape_last):
        raise ValueError("%s must have %d values per row, got shape %s" % (name, shape_last, arr.shape))
    return arr, arr.ctypes.data_as(_capi.c_float_p)


def _vec3(v, name):
    arr = _real(v, name).reshape(-1)
    if arr.size != 3:
        raise ValueError("%s must have 3 values" % name)
    return arr


def _vec3p(v, name):
    """_vec3 and its pointer (the array must stay referenced while the pointer is used)."""
    arr = _vec3(v, name)
    return arr, arr.ctypes.data_as(_capi.c_float_p)


def _mesh(positions, indices):
    """(n, 3) float32 positions and (m, 3) uint32 indices, C-contiguous, with their pointers and counts."""
    p, pp = _floats(positions, 3, "positions")
    i = np.ascontiguousarray(indices, dtype=np.uint32)
    if i.ndim == 0 or i.shape[-1] != 3:
        raise ValueError("indices must have 3 values per row, got shape %s" % (i.shape,))
    return (p, i), (pp, p.size // 3, i.ctypes.data_as(_capi.c_uint32_p), i.size // 3)


def version():
    return lib.vrcGetVersion().decode()


def devices():
    """One line per OpenCL device: "P:D platform / device (type)"."""
    n = lib.vrcGetDeviceCount()
    if n < 0:
        _raise_last()
    out = []
    for i in range(n):
        buf = ctypes.create_string_buffer(512)
        _check(lib.vrcGetDeviceDescription(i, buf, len(buf)))
        out.append(buf.value.decode())
    return out


def integrator_options(integrator):
    """The renderer options of integrator "pt", "rc", "pm" or "auto", from the library's table: one dict each
    with name, type ("int" or "float"), default, min, max (the range accepted) and description."""
    n = lib.vrcGetIntegratorOptionCount(integrator.encode())
    if n < 0:
        _raise_last()
    out = []
    for i in range(n):
        info = _capi.OptionInfo()
        _check(lib.vrcGetIntegratorOption(integrator.encode(), i, ctypes.byref(info)))
        out.append({"name": info.name.decode(), "type": "int" if info.type == 0 else "float",
                    "default": info.default_value, "min": info.min_value, "max": info.max_value,
                    "description": info.description.decode()})
    return out


class _Owned:
    """Releases its handle once, when closed or collected; usable as a context manager."""
    _release = None

    def close(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            type(self)._release(h)

    def __del__(self):
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def handle(self):
        if not self._h:
            raise VrcError(3, "%s was closed" % type(self).__name__)
        return self._h


def _colour(c):
    """A number means that value in all three channels, as in the JSON format."""
    return (c, c, c) if np.ndim(c) == 0 else c


class Device(_Owned):
    """An OpenCL device vrc renders on: Device() the default ($VRC_DEVICE or the first), Device("cpu"),
    Device("gpu"), Device("P:D"); Device.from_pyopencl(queue) shares a pyopencl context and queue."""
    _release = staticmethod(lib.vrcReleaseDevice)

    def __init__(self, spec=None, _handle_value=None):
        self._h = None
        if _handle_value is not None:
            self._h = _handle_value
        else:
            self._h = _handle(lib.vrcNewDevice(spec.encode() if spec else None))
        self._keep = None

    @classmethod
    def from_pyopencl(cls, queue):
        """vrc on the caller's pyopencl CommandQueue (its context and device): vrc creates no context of
        its own, and buffers of either side live on the same context."""
        h = lib.vrcNewDeviceFromCL(ctypes.c_void_p(queue.context.int_ptr), ctypes.c_void_p(queue.device.int_ptr),
                                   ctypes.c_void_p(queue.int_ptr))
        d = cls(_handle_value=_handle(h))
        d._keep = queue  # the queue (and its context) must outlive the device
        return d

    def info(self, name):
        """"name", "platform", "type" ("cpu"/"gpu"/"other") or "spec"."""
        s = lib.vrcGetDeviceString(self.handle, name.encode())
        if s is None:
            _raise_last(self.handle)
        return s.decode()


class Scene(_Owned):
    """A scene on a device: load JSON (docs/scene-format.md), add meshes from numpy, set the camera,
    commit() before rendering or querying."""
    _release = staticmethod(lib.vrcReleaseScene)

    def __init__(self, device):
        self._h = None
        self.device = device
        self._h = _handle(lib.vrcNewScene(device.handle), device.handle)

    def load_file(self, path):
        _check(lib.vrcSceneLoadFile(self.handle, _path(path)), self.device.handle)
        return self

    def load(self, description, base_dir=None):
        """A JSON scene as a string or a dict; base_dir resolves relative paths in it."""
        text = description if isinstance(description, str) else json.dumps(description)
        _check(lib.vrcSceneLoadString(self.handle, text.encode(), _path(base_dir) if base_dir else None),
               self.device.handle)
        return self

    def add_mesh(self, positions, indices, albedo=(0.5, 0.5, 0.5), emission=(0.0, 0.0, 0.0)):
        """positions: (n, 3) floats; indices: (m, 3) vertex indices, counter-clockwise from the front."""
        _keep, mesh = _mesh(positions, indices)
        (a, ap), (e, ep) = _vec3p(_colour(albedo), "albedo"), _vec3p(_colour(emission), "emission")
        _check(lib.vrcSceneAddMesh(self.handle, *mesh, ap, ep), self.device.handle)
        return self

    # Typed scene data (docs/c-api.md): the same items and checks as the JSON format's.
    def add_point_light(self, position, intensity=(1, 1, 1)):
        (p, pp), (i, ip) = _vec3p(position, "position"), _vec3p(_colour(intensity), "intensity")
        _check(lib.vrcSceneAddPointLight(self.handle, pp, ip), self.device.handle)
        return self

    def add_cosine_light(self, position, direction, intensity=(1, 1, 1)):
        (p, pp), (d, dp) = _vec3p(position, "position"), _vec3p(direction, "direction")
        i, ip = _vec3p(_colour(intensity), "intensity")
        _check(lib.vrcSceneAddCosineLight(self.handle, pp, dp, ip), self.device.handle)
        return self

    def add_spot_light(self, position, direction, intensity=(1, 1, 1), cutoff_angle=20.0, beam_width=None):
        """Mitsuba 3 spot; beam_width defaults to 3/4 of cutoff_angle (degrees), as in JSON."""
        (p, pp), (d, dp) = _vec3p(position, "position"), _vec3p(direction, "direction")
        i, ip = _vec3p(_colour(intensity), "intensity")
        beam = 0.75 * cutoff_angle if beam_width is None else beam_width
        _check(lib.vrcSceneAddSpotLight(self.handle, pp, dp, ip, float(cutoff_angle), float(beam)),
               self.device.handle)
        return self

    def add_directional_light(self, direction, irradiance=(1, 1, 1)):
        (d, dp), (e, ep) = _vec3p(direction, "direction"), _vec3p(_colour(irradiance), "irradiance")
        _check(lib.vrcSceneAddDirectionalLight(self.handle, dp, ep), self.device.handle)
        return self

    def add_homogeneous_medium(self, positions, indices, sigma_t=1.0, albedo=0.8, g=0.0):
        """A medium inside the closed mesh (positions (n, 3), indices (m, 3), normals outward)."""
        _keep, mesh = _mesh(positions, indices)
        (s, sp), (a, ap) = _vec3p(_colour(sigma_t), "sigma_t"), _vec3p(_colour(albedo), "albedo")
        _check(lib.vrcSceneAddHomogeneousMedium(self.handle, sp, ap, float(g), *mesh), self.device.handle)
        return self

    def add_grid_medium(self, density, origin=(0, 0, 0), voxel_size=1.0, sigma_t=1.0, albedo=0.8, g=0.0,
                        positions=None, indices=None):
        """A heterogeneous medium from a numpy density array of shape (nz, ny, nx) (x fastest), voxel
        (x, y, z) centred at origin + voxel_size * (x + 1/2, y + 1/2, z + 1/2); sigma_t per unit density.
        Boundary: the closed mesh (positions, indices), or by default the array's box."""
        d = _real(density, "density")
        if d.ndim != 3:
            raise ValueError("density must be a 3D array (nz, ny, nx), got shape %s" % (d.shape,))
        nz, ny, nx = d.shape
        (o, op), (s, sp), (a, ap) = (_vec3p(origin, "origin"), _vec3p(_colour(sigma_t), "sigma_t"),
                                     _vec3p(_colour(albedo), "albedo"))
        _keep, mesh = _mesh(positions, indices) if positions is not None else (None, (None, 0, None, 0))
        _check(lib.vrcSceneAddGridMedium(self.handle, d.ctypes.data_as(_capi.c_float_p), nx, ny, nz, op,
                                         float(voxel_size), sp, ap, float(g), *mesh), self.device.handle)
        return self

    def add_grid_medium_file(self, path, grid=None, sigma_t=1.0, albedo=0.8, g=0.0, positions=None, indices=None):
        """A heterogeneous medium from an OpenVDB file's float grid (default: the first)."""
        (s, sp), (a, ap) = _vec3p(_colour(sigma_t), "sigma_t"), _vec3p(_colour(albedo), "albedo")
        _keep, mesh = _mesh(positions, indices) if positions is not None else (None, (None, 0, None, 0))
        _check(lib.vrcSceneAddGridMediumFile(self.handle, _path(path), grid.encode() if grid else None, sp, ap,
                                             float(g), *mesh), self.device.handle)
        return self

    def load_frame(self, path, frame):
        """Frame `frame` of an animated scene file, replacing the scene's content."""
        _check(lib.vrcSceneLoadFileFrame(self.handle, _path(path), int(frame)), self.device.handle)
        return self

    @property
    def frame_count(self):
        n = ctypes.c_int(0)
        _check(lib.vrcGetSceneFrameCount(self.handle, ctypes.byref(n)), self.device.handle)
        return n.value

    def set_camera(self, origin, target, up=(0, 1, 0), fov=45.0, width=64, height=64):
        o, t, u = _vec3(origin, "origin"), _vec3(target, "target"), _vec3(up, "up")
        _check(lib.vrcSceneSetCamera(self.handle, o.ctypes.data_as(_capi.c_float_p), t.ctypes.data_as(_capi.c_float_p),
                                     u.ctypes.data_as(_capi.c_float_p), float(fov), int(width), int(height)),
               self.device.handle)
        return self

    def commit(self):
        _check(lib.vrcCommitScene(self.handle), self.device.handle)
        return self

    def warnings(self):
        """The last commit's warnings (vrcGetSceneWarnings): a list of one-line strings."""
        s = lib.vrcGetSceneWarnings(self.handle)
        if s is None:
            _raise_last(self.device.handle)
        return json.loads(s.decode())

    def in_scattering(self, points, directions=None, components=COMPONENT_ALL, samples=64, seed=0, gradient=False):
        """In-scattered radiance (n, 3) at points (n, 3) of the committed scene, and with gradient=True
        its gradient (n, 3 channels, 3 axes) too (vrcQueryInScattering)."""
        p, pp = _floats(points, 3, "points")
        n = p.size // 3
        dp = None
        if directions is not None:
            d, dp = _floats(directions, 3, "directions")
            if d.size != p.size:
                raise ValueError("directions must have as many rows as points")
        radiance = np.zeros((n, 3), np.float32)
        grad = np.zeros((n, 3, 3), np.float32) if gradient else None
        _check(lib.vrcQueryInScattering(self.handle, pp, dp, n, int(components), int(samples), int(seed) & 0xFFFFFFFF,
                                        radiance.ctypes.data_as(_capi.c_float_p),
                                        grad.ctypes.data_as(_capi.c_float_p) if gradient else None),
               self.device.handle)
        return (radiance, grad) if gradient else radiance

    def in_scattering_cl(self, points, directions=None, components=COMPONENT_ALL, samples=64, seed=0,
                         gradient=False):
        """in_scattering on the device (vrcQueryInScatteringCL): points (and directions) are
        pyopencl.array.Array (n, 3) float32 on the context of a Device.from_pyopencl; returns the
        radiance (n, 3) (and gradient (n, 3, 3)) as new pyopencl arrays on that context and queue,
        written there by vrc without going through host memory."""
        import pyopencl.array as cla
        queue = self.device._keep
        if queue is None:
            raise VrcError(2, "in_scattering_cl needs a Device.from_pyopencl (buffers on the caller's context)")

        def device_vec3s(a, name):
            if not isinstance(a, cla.Array) or a.dtype != np.float32 or a.ndim != 2 or a.shape[1] != 3 \
                    or not a.flags.c_contiguous:
                raise ValueError("%s must be a C-contiguous pyopencl.array.Array of shape (n, 3), float32" % name)
            if a.offset:
                raise ValueError("%s must start at its buffer's beginning (offset 0)" % name)
            return a

        p = device_vec3s(points, "points")
        n = p.shape[0]
        d = None
        if directions is not None:
            d = device_vec3s(directions, "directions")
            if d.shape[0] != n:
                raise ValueError("directions must have as many rows as points")
        radiance = cla.empty(queue, (n, 3), np.float32)
        grad = cla.empty(queue, (n, 3, 3), np.float32) if gradient else None
        _check(lib.vrcQueryInScatteringCL(self.handle, p.base_data.int_ptr, d.base_data.int_ptr if d is not None else None,
                                          n, int(components), int(samples), int(seed) & 0xFFFFFFFF,
                                          radiance.base_data.int_ptr, grad.base_data.int_ptr if gradient else None),
               self.device.handle)
        return (radiance, grad) if gradient else radiance


class Renderer(_Owned):
    """A renderer running integrator "pt", "rc", "pm" or "auto" (which chooses pt or rc by the time to a target) over a committed scene; options by name."""
    _release = staticmethod(lib.vrcReleaseRenderer)

    def __init__(self, device, integrator="pt", scene=None, **options):
        self._h = None
        self.device = device
        self._h = _handle(lib.vrcNewRenderer(device.handle, integrator.encode()), device.handle)
        # Each option's type and range, from the integrator's table.
        self._specs = {o["name"]: o for o in integrator_options(integrator)}
        self._scene = None
        if scene is not None:
            self.set_scene(scene)
        for name, value in options.items():
            self[name] = value

    def set_scene(self, scene):
        _check(lib.vrcSetRendererScene(self.handle, scene.handle), self.device.handle)
        self._scene = scene
        return self

    def _is_int(self, name):
        # A name the table lacks goes to the float calls, whose error names it.
        spec = self._specs.get(name)
        return spec is not None and spec["type"] == "int"

    def __setitem__(self, name, value):
        spec = self._specs.get(name)
        # bool is an int to Python; an option takes a number, not a truth value.
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise VrcError(2, "renderer option '%s' takes a number, got %r" % (name, value))
        if spec is not None and spec["type"] == "int":
            if isinstance(value, numbers.Integral):
                v = int(value)
            else:
                f = float(value)
                if not f.is_integer():
                    raise VrcError(2, "renderer option '%s' takes an integer, got %r" % (name, value))
                v = int(f)
            # Checked here, before ctypes wraps it to 32 bits (2**32 + 3 became 3).
            if not spec["min"] <= v <= spec["max"]:
                raise VrcError(2, "renderer option '%s' = %d is out of range [%d, %d]"
                               % (name, v, int(spec["min"]), int(spec["max"])))
            _check(lib.vrcSetRenderer1i(self.handle, name.encode(), v), self.device.handle)
        else:
            try:
                f = float(value)
            except OverflowError:
                raise VrcError(2, "renderer option '%s' = %r is not a float" % (name, value)) from None
            if spec is not None and not spec["min"] <= f <= spec["max"]:
                raise VrcError(2, "renderer option '%s' = %g is out of range [%g, %g]"
                               % (name, f, spec["min"], spec["max"]))
            _check(lib.vrcSetRenderer1f(self.handle, name.encode(), f), self.device.handle)

    def __getitem__(self, name):
        if self._is_int(name):
            v = ctypes.c_int()
            _check(lib.vrcGetRenderer1i(self.handle, name.encode(), ctypes.byref(v)), self.device.handle)
        else:
            v = ctypes.c_float()
            _check(lib.vrcGetRenderer1f(self.handle, name.encode(), ctypes.byref(v)), self.device.handle)
        return v.value

    def render(self, progress=None, on_pass=None):
        """Renders (blocking) and returns the image, (height, width, 3) float32 linear RGB. progress:
        called with a fraction in [0, 1]; returning False cancels (VrcError code "CANCELLED"). Ctrl-C
        cancels the render at its next pass and raises KeyboardInterrupt here. on_pass: with
        target_error or time_limit set, called after each pass as on_pass(index, error_estimate,
        image so far) (estimate -1 before the second pass); returning False cancels."""
        raised, signals = [], []

        def pass_trampoline(_user, index, estimate, rgb, width, height):
            try:
                if signals:
                    return False
                image = np.ctypeslib.as_array(rgb, shape=(height, width, 3)).copy()
                return on_pass(index, estimate, image) is not False
            except BaseException as e:  # as the progress trampoline: cancel, re-raise after vrcRender
                raised.append(e)
                return False
        pass_callback = _capi.PassFunction(pass_trampoline if on_pass is not None else 0)

        # Always installed: the library calls it on this thread between passes, and running Python
        # code there is what lets a pending signal's handler run.
        def trampoline(_user, fraction):
            try:
                if signals:
                    return False
                return progress is None or progress(fraction) is not False
            except BaseException as e:  # must not unwind through C: cancel, re-raise after vrcRender
                raised.append(e)
                return False
        callback = _capi.ProgressFunction(trampoline)
        # SIGINT's handler would raise KeyboardInterrupt on entering the callback, before its try
        # (ctypes would print and drop it): while rendering, the handler only records the signal;
        # the previous handler runs once the library has returned.
        previous = signal.getsignal(signal.SIGINT)
        if previous in (signal.SIG_IGN, None):
            previous = None  # ignored (or set outside Python): leave it so
        else:
            try:
                signal.signal(signal.SIGINT, lambda signum, frame: signals.append((signum, frame)))
            except ValueError:  # not the main thread: signals are not delivered here anyway
                previous = None
        try:
            _check(lib.vrcSetRendererProgressFunction(self.handle, callback, None), self.device.handle)
            _check(lib.vrcSetRendererPassFunction(self.handle, pass_callback, None), self.device.handle)
            try:
                code = lib.vrcRender(self.handle)
            finally:
                lib.vrcSetRendererProgressFunction(self.handle, _capi.ProgressFunction(0), None)
                lib.vrcSetRendererPassFunction(self.handle, _capi.PassFunction(0), None)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        interrupted = signals or (raised and not isinstance(raised[0], Exception))
        if interrupted and code != 0:
            # Cancelled for the signal: clear the library's pending CANCELLED error, then do what the
            # signal would have done (KeyboardInterrupt for the default handler).
            lib.vrcGetError(self.device.handle, ctypes.byref(ctypes.c_char_p()))
        if signals:
            if callable(previous):
                previous(*signals[0])  # default_int_handler raises KeyboardInterrupt
            else:
                raise KeyboardInterrupt  # SIG_DFL would end the process; the caller can catch this
        if raised and not isinstance(raised[0], Exception):
            raise raised[0]
        _check(code, self.device.handle)
        return self.image()

    def image(self, name=None):
        """The last render's image, or an auxiliary one by name ("records", "heatmap" for rc)."""
        w, h = ctypes.c_int(), ctypes.c_int()
        _check(lib.vrcGetFramebufferSize(self.handle, ctypes.byref(w), ctypes.byref(h)), self.device.handle)
        out = np.zeros((h.value, w.value, 3), np.float32)
        ptr = out.ctypes.data_as(_capi.c_float_p)
        if name is None:
            _check(lib.vrcGetFramebuffer(self.handle, ptr, out.size), self.device.handle)
        else:
            _check(lib.vrcGetRendererImage(self.handle, name.encode(), ptr, out.size), self.device.handle)
        return out

    def plan(self):
        """The effects plan for the scene and options (docs/plan.md) as a dict: {"effects": [...], ...}."""
        s = lib.vrcGetRendererPlan(self.handle)
        if s is None:
            _raise_last(self.device.handle)
        return json.loads(s.decode())

    def force(self, effect, value):
        """Overrides the planner: effect "ss_lights", "ss_surfaces", "ms", "surface_cache", "light:N";
        value "on", "off" or "auto" (or True / False / None)."""
        value = {True: "on", False: "off", None: "auto"}.get(value, value)
        _check(lib.vrcSetRendererForce(self.handle, effect.encode(), str(value).encode()), self.device.handle)

    def stats(self):
        s = lib.vrcGetRendererStats(self.handle)
        if s is None:
            _raise_last(self.device.handle)
        return json.loads(s.decode())

    def error_estimate(self):
        """The last render's estimated relMSE (from its passes: options target_error, time_limit;
        docs/c-api.md), or None after a render of one pass."""
        return self.stats().get("error_estimate")


def write_image(path, rgb):
    """rgb: (height, width, 3) linear floats to .exr (float) or .png (8-bit sRGB)."""
    a = _real(rgb, "rgb")
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError("rgb must have shape (height, width, 3), got %s" % (a.shape,))
    _check(lib.vrcWriteImage(_path(path), a.ctypes.data_as(_capi.c_float_p), a.shape[1], a.shape[0]))


def read_image(path):
    w, h = ctypes.c_int(), ctypes.c_int()
    _check(lib.vrcReadImage(_path(path), None, 0, ctypes.byref(w), ctypes.byref(h)))
    out = np.zeros((h.value, w.value, 3), np.float32)
    _check(lib.vrcReadImage(_path(path), out.ctypes.data_as(_capi.c_float_p), out.size, ctypes.byref(w),
                            ctypes.byref(h)))
    return out

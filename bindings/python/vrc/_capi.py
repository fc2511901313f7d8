"""ctypes declarations of the C API (include/vrc.h) and how libvrc is found.

ctypes rather than a compiled extension: the C API is plain C with opaque handles, so the binding
needs no compiler, no build step beyond libvrc itself and no ABI tie to one Python version; numpy
arrays pass by pointer without a copy, and pyopencl objects by their integer handles."""
import ctypes
import ctypes.util
import os

_HERE = os.path.dirname(os.path.abspath(__file__))


def _candidates():
    env = os.environ.get("VRC_LIBRARY")
    if env:
        yield env
    # Copied in at install (setup.py), or the build folder of the source tree this package sits in.
    yield os.path.join(_HERE, "libvrc.so.0")
    yield os.path.normpath(os.path.join(_HERE, "..", "..", "..", "build", "libvrc.so.0"))
    found = ctypes.util.find_library("vrc")
    if found:
        yield found


def _load():
    tried = []
    for path in _candidates():
        if os.path.sep in path and not os.path.exists(path):
            tried.append(path)
            continue
        try:
            return ctypes.CDLL(path)
        except OSError as e:
            tried.append("%s (%s)" % (path, e))
    raise ImportError("vrc: libvrc not found; set VRC_LIBRARY to libvrc.so.0 or build it with "
                      "scripts/build.sh (tried: %s)" % ", ".join(tried))


lib = _load()

c_float_p = ctypes.POINTER(ctypes.c_float)
c_uint32_p = ctypes.POINTER(ctypes.c_uint32)
Handle = ctypes.c_void_p
ProgressFunction = ctypes.CFUNCTYPE(ctypes.c_bool, ctypes.c_void_p, ctypes.c_double)
PassFunction = ctypes.CFUNCTYPE(ctypes.c_bool, ctypes.c_void_p, ctypes.c_int, ctypes.c_double,
                                ctypes.POINTER(ctypes.c_float), ctypes.c_int, ctypes.c_int)


class OptionInfo(ctypes.Structure):
    """VRCOptionInfo: one renderer option of an integrator's table."""
    _fields_ = [("name", ctypes.c_char_p), ("type", ctypes.c_int), ("default_value", ctypes.c_double),
                ("min_value", ctypes.c_double), ("max_value", ctypes.c_double), ("description", ctypes.c_char_p)]


_SIGNATURES = {
    "vrcGetVersion": (ctypes.c_char_p, []),
    "vrcGetError": (ctypes.c_int, [Handle, ctypes.POINTER(ctypes.c_char_p)]),
    "vrcGetDeviceCount": (ctypes.c_int, []),
    "vrcGetDeviceDescription": (ctypes.c_int, [ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t]),
    "vrcNewDevice": (Handle, [ctypes.c_char_p]),
    "vrcNewDeviceFromCL": (Handle, [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]),
    "vrcRetainDevice": (None, [Handle]),
    "vrcReleaseDevice": (None, [Handle]),
    "vrcGetDeviceString": (ctypes.c_char_p, [Handle, ctypes.c_char_p]),
    "vrcNewScene": (Handle, [Handle]),
    "vrcReleaseScene": (None, [Handle]),
    "vrcSceneLoadFile": (ctypes.c_int, [Handle, ctypes.c_char_p]),
    "vrcSceneLoadString": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_char_p]),
    "vrcSceneAddMesh": (ctypes.c_int, [Handle, c_float_p, ctypes.c_size_t, c_uint32_p, ctypes.c_size_t,
                                       c_float_p, c_float_p]),
    "vrcSceneSetCamera": (ctypes.c_int, [Handle, c_float_p, c_float_p, c_float_p, ctypes.c_float, ctypes.c_int,
                                         ctypes.c_int]),
    "vrcCommitScene": (ctypes.c_int, [Handle]),
    "vrcGetSceneWarnings": (ctypes.c_char_p, [Handle]),
    "vrcQueryInScattering": (ctypes.c_int, [Handle, c_float_p, c_float_p, ctypes.c_size_t, ctypes.c_uint,
                                            ctypes.c_int, ctypes.c_uint, c_float_p, c_float_p]),
    "vrcQueryInScatteringCL": (ctypes.c_int, [Handle, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                              ctypes.c_uint, ctypes.c_int, ctypes.c_uint, ctypes.c_void_p,
                                              ctypes.c_void_p]),
    "vrcSceneAddPointLight": (ctypes.c_int, [Handle, c_float_p, c_float_p]),
    "vrcSceneAddCosineLight": (ctypes.c_int, [Handle, c_float_p, c_float_p, c_float_p]),
    "vrcSceneAddSpotLight": (ctypes.c_int, [Handle, c_float_p, c_float_p, c_float_p, ctypes.c_float,
                                            ctypes.c_float]),
    "vrcSceneAddDirectionalLight": (ctypes.c_int, [Handle, c_float_p, c_float_p]),
    "vrcSceneAddGridMedium": (ctypes.c_int, [Handle, c_float_p, ctypes.c_int, ctypes.c_int, ctypes.c_int, c_float_p,
                                             ctypes.c_float, c_float_p, c_float_p, ctypes.c_float, c_float_p,
                                             ctypes.c_size_t, c_uint32_p, ctypes.c_size_t]),
    "vrcSceneAddGridMediumFile": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_char_p, c_float_p, c_float_p,
                                                 ctypes.c_float, c_float_p, ctypes.c_size_t, c_uint32_p,
                                                 ctypes.c_size_t]),
    "vrcSceneLoadFileFrame": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_int]),
    "vrcGetSceneFrameCount": (ctypes.c_int, [Handle, ctypes.POINTER(ctypes.c_int)]),
    "vrcSceneAddHomogeneousMedium": (ctypes.c_int, [Handle, c_float_p, c_float_p, ctypes.c_float, c_float_p,
                                                    ctypes.c_size_t, c_uint32_p, ctypes.c_size_t]),
    "vrcNewRenderer": (Handle, [Handle, ctypes.c_char_p]),
    "vrcReleaseRenderer": (None, [Handle]),
    "vrcSetRendererScene": (ctypes.c_int, [Handle, Handle]),
    "vrcGetIntegratorOptionCount": (ctypes.c_int, [ctypes.c_char_p]),
    "vrcGetIntegratorOption": (ctypes.c_int, [ctypes.c_char_p, ctypes.c_int, ctypes.POINTER(OptionInfo)]),
    "vrcSetRenderer1i": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_int]),
    "vrcSetRenderer1f": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_float]),
    "vrcGetRenderer1i": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]),
    "vrcGetRenderer1f": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.POINTER(ctypes.c_float)]),
    "vrcSetRendererProgressFunction": (ctypes.c_int, [Handle, ProgressFunction, ctypes.c_void_p]),
    "vrcSetRendererPassFunction": (ctypes.c_int, [Handle, PassFunction, ctypes.c_void_p]),
    "vrcRender": (ctypes.c_int, [Handle]),
    "vrcGetFramebufferSize": (ctypes.c_int, [Handle, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]),
    "vrcGetFramebuffer": (ctypes.c_int, [Handle, c_float_p, ctypes.c_size_t]),
    "vrcGetRendererImage": (ctypes.c_int, [Handle, ctypes.c_char_p, c_float_p, ctypes.c_size_t]),
    "vrcGetRendererStats": (ctypes.c_char_p, [Handle]),
    "vrcGetRendererPlan": (ctypes.c_char_p, [Handle]),
    "vrcSetRendererForce": (ctypes.c_int, [Handle, ctypes.c_char_p, ctypes.c_char_p]),
    "vrcWriteImage": (ctypes.c_int, [ctypes.c_char_p, c_float_p, ctypes.c_int, ctypes.c_int]),
    "vrcReadImage": (ctypes.c_int, [ctypes.c_char_p, c_float_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_int),
                                    ctypes.POINTER(ctypes.c_int)]),
}

for _name, (_res, _args) in _SIGNATURES.items():
    _f = getattr(lib, _name)
    _f.restype = _res
    _f.argtypes = _args

# VRCError codes (include/vrc.h).
ERROR_NAMES = {0: "NONE", 1: "UNKNOWN", 2: "INVALID_ARGUMENT", 3: "INVALID_OPERATION", 4: "OUT_OF_MEMORY",
               5: "NO_DEVICE", 6: "DEVICE", 7: "IO", 8: "PARSE", 9: "CANCELLED"}
COMPONENT_SS_LIGHTS, COMPONENT_SS_SURFACES, COMPONENT_MS = 0x1, 0x2, 0x4

// Guard for the headless core: quadsight_core may not include hidapi.h.
// Put windowing and device code in ui/ or hw/hidapi instead (DESIGN.md, Layout).
#error "quadsight_core is headless: <hidapi.h> is not allowed in core/ (move this code to ui/ or the hidapi target)"

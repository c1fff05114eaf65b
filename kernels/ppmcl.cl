/* The renderer's OpenCL program: every pass, specialised by the -D options of
 * host/device/kernel_options.cpp. */
#include "eye.cl"
#include "photon.cl"
#include "direct.cl"
#include "batch.cl"
#include "auxiliary.cl"

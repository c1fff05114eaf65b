/* The scene as one value: a tracing kernel takes SCENE_PARAMETERS first (the buffers of
 * SCENE_BUFFERS, kernels/shared/pass_parameters.h, in that order) and gathers them with
 * SCENE_VIEW, so the functions below it take one SceneView instead of eight pointers. */
#ifndef PPMCL_SCENE_VIEW_H
#define PPMCL_SCENE_VIEW_H

#include "shared/pass_parameters.h"
#include "shared/types.h"

#define SCENE_VIEW_FIELD(type, name) __global const type* name;
typedef struct {
    SCENE_BUFFERS(SCENE_VIEW_FIELD)
    int lightCount;
} SceneView;
#undef SCENE_VIEW_FIELD

/* Each buffer as a parameter, each followed by a comma: the kernel's own arguments follow. */
#define SCENE_PARAMETER(type, name) __global const type* name,
#define SCENE_PARAMETERS SCENE_BUFFERS(SCENE_PARAMETER)
#define SCENE_INITIALISER(type, name) name,
#define SCENE_VIEW(lightCountValue) {SCENE_BUFFERS(SCENE_INITIALISER) (lightCountValue)}

#endif

// Field lists of the Foxglove SDK's published JSON schemas (foxglove/foxglove-sdk,
// schemas/jsonschema/*.json at ca8a1ced73b2737d03e2e3f282b57359a1a4cb72), reduced to shape:
// an object lists its properties (every one required, as in those schemas), an array holds its
// item's shape, a leaf is its JSON type, "enum:a,b" the allowed constants, "base64" bytes.
// Used by the MCAP read-back test and the Foxglove WebSocket client test to check every
// decoded message field by field, independently of the server's own schema builder.

export const FOXGLOVE_FIELDS = 
{
 "foxglove.LaserScan": {
  "timestamp": {
   "sec": "integer",
   "nsec": "integer"
  },
  "frame_id": "string",
  "pose": {
   "position": {
    "x": "number",
    "y": "number",
    "z": "number"
   },
   "orientation": {
    "x": "number",
    "y": "number",
    "z": "number",
    "w": "number"
   }
  },
  "start_angle": "number",
  "end_angle": "number",
  "ranges": [
   "number"
  ],
  "intensities": [
   "number"
  ]
 },
 "foxglove.Grid": {
  "timestamp": {
   "sec": "integer",
   "nsec": "integer"
  },
  "frame_id": "string",
  "pose": {
   "position": {
    "x": "number",
    "y": "number",
    "z": "number"
   },
   "orientation": {
    "x": "number",
    "y": "number",
    "z": "number",
    "w": "number"
   }
  },
  "column_count": "integer",
  "cell_size": {
   "x": "number",
   "y": "number"
  },
  "row_stride": "integer",
  "cell_stride": "integer",
  "fields": [
   {
    "name": "string",
    "offset": "integer",
    "type": "enum:0,1,2,3,4,5,6,7,8"
   }
  ],
  "data": "base64"
 },
 "foxglove.FrameTransforms": {
  "transforms": [
   {
    "timestamp": {
     "sec": "integer",
     "nsec": "integer"
    },
    "parent_frame_id": "string",
    "child_frame_id": "string",
    "translation": {
     "x": "number",
     "y": "number",
     "z": "number"
    },
    "rotation": {
     "x": "number",
     "y": "number",
     "z": "number",
     "w": "number"
    }
   }
  ]
 },
 "foxglove.PoseInFrame": {
  "timestamp": {
   "sec": "integer",
   "nsec": "integer"
  },
  "frame_id": "string",
  "pose": {
   "position": {
    "x": "number",
    "y": "number",
    "z": "number"
   },
   "orientation": {
    "x": "number",
    "y": "number",
    "z": "number",
    "w": "number"
   }
  }
 },
 "foxglove.SceneUpdate": {
  "deletions": [
   {
    "timestamp": {
     "sec": "integer",
     "nsec": "integer"
    },
    "type": "enum:0,1",
    "id": "string"
   }
  ],
  "entities": [
   {
    "timestamp": {
     "sec": "integer",
     "nsec": "integer"
    },
    "frame_id": "string",
    "id": "string",
    "lifetime": {
     "sec": "integer",
     "nsec": "integer"
    },
    "frame_locked": "boolean",
    "metadata": [
     {
      "key": "string",
      "value": "string"
     }
    ],
    "arrows": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "shaft_length": "number",
      "shaft_diameter": "number",
      "head_length": "number",
      "head_diameter": "number",
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      }
     }
    ],
    "cubes": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "size": {
       "x": "number",
       "y": "number",
       "z": "number"
      },
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      }
     }
    ],
    "spheres": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "size": {
       "x": "number",
       "y": "number",
       "z": "number"
      },
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      }
     }
    ],
    "cylinders": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "size": {
       "x": "number",
       "y": "number",
       "z": "number"
      },
      "bottom_scale": "number",
      "top_scale": "number",
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      }
     }
    ],
    "lines": [
     {
      "type": "enum:0,1,2",
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "thickness": "number",
      "scale_invariant": "boolean",
      "points": [
       {
        "x": "number",
        "y": "number",
        "z": "number"
       }
      ],
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      },
      "colors": [
       {
        "r": "number",
        "g": "number",
        "b": "number",
        "a": "number"
       }
      ],
      "indices": [
       "integer"
      ]
     }
    ],
    "triangles": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "points": [
       {
        "x": "number",
        "y": "number",
        "z": "number"
       }
      ],
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      },
      "colors": [
       {
        "r": "number",
        "g": "number",
        "b": "number",
        "a": "number"
       }
      ],
      "indices": [
       "integer"
      ]
     }
    ],
    "texts": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "billboard": "boolean",
      "font_size": "number",
      "scale_invariant": "boolean",
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      },
      "text": "string"
     }
    ],
    "models": [
     {
      "pose": {
       "position": {
        "x": "number",
        "y": "number",
        "z": "number"
       },
       "orientation": {
        "x": "number",
        "y": "number",
        "z": "number",
        "w": "number"
       }
      },
      "scale": {
       "x": "number",
       "y": "number",
       "z": "number"
      },
      "color": {
       "r": "number",
       "g": "number",
       "b": "number",
       "a": "number"
      },
      "override_color": "boolean",
      "url": "string",
      "media_type": "string",
      "data": "base64"
     }
    ]
   }
  ]
 },
 "foxglove.Log": {
  "timestamp": {
   "sec": "integer",
   "nsec": "integer"
  },
  "level": "enum:0,1,2,3,4,5",
  "message": "string",
  "name": "string",
  "file": "string",
  "line": "integer"
 }
}
;

// safenav's own controller topic (docs/api.md, "Foxglove channels").
export const SAFENAV_CONTROLLER_FIELDS = {
  timestamp: { sec: "integer", nsec: "integer" },
  seq: "integer", v: "number", omega: "number", cmd_v: "number", cmd_omega: "number",
  V1: "number|null", V2: "number|null", clearance: "number|null", z_safe: "number",
  qp_solve_us: "number", qp_status: "string", control_status: "string", mode: "enum:z1,z2",
  nav: "string", estop: "boolean", cycle_ms: "number", overruns: "integer",
};

const BASE64 = /^[A-Za-z0-9+/]*={0,2}$/;

function leafOk(value, type) {
  return type.split("|").some((t) => {
    if (t === "null") return value === null;
    if (t === "number") return typeof value === "number" && Number.isFinite(value);
    if (t === "integer") return Number.isInteger(value);
    if (t === "string") return typeof value === "string";
    if (t === "boolean") return typeof value === "boolean";
    if (t === "base64") return typeof value === "string" && value.length % 4 === 0 && BASE64.test(value);
    if (t.startsWith("enum:")) return t.slice(5).split(",").some((c) => String(value) === c);
    throw new Error(`unknown leaf type ${t}`);
  });
}

/** Every mismatch between `value` and `shape` as "path: problem" (empty = valid). */
export function validate(value, shape, path = "$") {
  if (typeof shape === "string") {
    return leafOk(value, shape) ? [] : [`${path}: ${JSON.stringify(value)} is not ${shape}`];
  }
  if (Array.isArray(shape)) {
    if (!Array.isArray(value)) return [`${path}: not an array`];
    return value.flatMap((v, i) => validate(v, shape[0], `${path}[${i}]`));
  }
  if (value === null || typeof value !== "object" || Array.isArray(value)) {
    return [`${path}: not an object`];
  }
  const errors = [];
  for (const key of Object.keys(shape)) {
    if (!(key in value)) errors.push(`${path}.${key}: missing`);
    else errors.push(...validate(value[key], shape[key], `${path}.${key}`));
  }
  for (const key of Object.keys(value)) {
    if (!(key in shape)) errors.push(`${path}.${key}: not in the schema`);
  }
  return errors;
}

/** The shape for a schema name, or undefined for a name we do not check field by field. */
export function shapeOf(schemaName) {
  if (schemaName === "safenav.Controller") return SAFENAV_CONTROLLER_FIELDS;
  return FOXGLOVE_FIELDS[schemaName];
}

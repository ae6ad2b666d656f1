#include "multirig/render/scene_file.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/base/json.h"

namespace multirig {
using nlohmann::json;

namespace {

const json& member(const json& j, const std::string& key, const std::string& where) {
    if (!j.contains(key)) throw Error(json_path(where, key), "missing");
    return j.at(key);
}

Imath::V3d vec3(const json& v, const std::string& where) {
    if (!v.is_array() || v.size() != 3) throw Error(where, "must be an array of 3 numbers");
    Imath::V3d out;
    for (int i = 0; i < 3; ++i) {
        if (!v[size_t(i)].is_number()) throw Error(where, "must be an array of 3 numbers");
        out[i] = v[size_t(i)].get<double>();
        if (!std::isfinite(out[i])) throw Error(where, "must be finite");
    }
    return out;
}

Imath::V3d vec3_key(const json& j, const std::string& key, const std::string& where) {
    return vec3(member(j, key, where), json_path(where, key));
}

Imath::V3f colour(const json& v, const std::string& where) {
    Imath::V3d c = vec3(v, where);
    for (int i = 0; i < 3; ++i)
        if (c[i] < 0) throw Error(where, "colour components must be >= 0");
    return Imath::V3f(float(c.x), float(c.y), float(c.z));
}

Imath::V3f colour_key(const json& j, const std::string& key, const std::string& where) {
    return colour(member(j, key, where), json_path(where, key));
}

float opacity_key(const json& j, const std::string& where) {
    double a = json_number_or(j, "opacity", 1.0, where);
    if (a < 0 || a > 1) throw Error(json_path(where, "opacity"), "must be in [0, 1]");
    return float(a);
}

double positive(const json& j, const std::string& key, const std::string& where) {
    double v = json_number(j, key, where);
    if (v <= 0) throw Error(json_path(where, key), "must be > 0");
    return v;
}

void two_colours(const json& t, Texture& tex, const std::string& where) {
    const json& c = member(t, "colors", where);
    std::string w = json_path(where, "colors");
    if (!c.is_array() || c.size() != 2) throw Error(w, "must be an array of 2 colours");
    tex.color = colour(c[0], w + "[0]");
    tex.color2 = colour(c[1], w + "[1]");
}

Texture parse_texture(const json& t, const std::string& where) {
    if (!t.is_object()) throw Error(where, "must be a JSON object");
    Texture tex;
    std::string type = json_string(t, "type", where);
    if (type == "solid") {
        json_check_keys(t, {"type", "color"}, where);
        tex.kind = Texture::Kind::Solid;
        tex.color = colour_key(t, "color", where);
    } else if (type == "checker") {
        json_check_keys(t, {"type", "colors", "size"}, where);
        tex.kind = Texture::Kind::Checker;
        two_colours(t, tex, where);
        tex.size = positive(t, "size", where);
    } else if (type == "stripes") {
        json_check_keys(t, {"type", "colors", "size", "axis"}, where);
        tex.kind = Texture::Kind::Stripes;
        two_colours(t, tex, where);
        tex.size = positive(t, "size", where);
        std::string axis = json_string_or(t, "axis", "u", where);
        if (axis != "u" && axis != "v")
            throw Error(json_path(where, "axis"), "must be \"u\" or \"v\"");
        tex.stripes_along_v = axis == "v";
    } else if (type == "lines") {
        json_check_keys(t, {"type", "color", "line_color", "width", "segments"}, where);
        tex.kind = Texture::Kind::Lines;
        tex.color = colour_key(t, "color", where);
        tex.color2 = colour_key(t, "line_color", where);
        tex.line_width = positive(t, "width", where);
        const json& segs = member(t, "segments", where);
        std::string ws = json_path(where, "segments");
        if (!segs.is_array()) throw Error(ws, "must be an array of [u0, v0, u1, v1]");
        for (size_t i = 0; i < segs.size(); ++i) {
            std::string wi = ws + "[" + std::to_string(i) + "]";
            const json& s = segs[i];
            if (!s.is_array() || s.size() != 4) throw Error(wi, "must be [u0, v0, u1, v1]");
            double v[4];
            for (size_t k = 0; k < 4; ++k) {
                if (!s[k].is_number() || !std::isfinite(s[k].get<double>()))
                    throw Error(wi, "must be [u0, v0, u1, v1] (finite numbers)");
                v[k] = s[k].get<double>();
            }
            tex.segments.push_back({{v[0], v[1]}, {v[2], v[3]}});
        }
    } else {
        throw Error(json_path(where, "type"),
                    "unknown texture type '" + type + "' (solid, checker, stripes, lines)");
    }
    return tex;
}

SceneObject parse_object(const json& o, const std::string& where) {
    if (!o.is_object()) throw Error(where, "must be a JSON object");
    SceneObject obj;
    std::string type = json_string(o, "type", where);
    obj.name = json_string_or(o, "name", "", where);
    if (type == "plane") {
        json_check_keys(
            o, {"type", "name", "point", "normal", "u_axis", "texture", "color", "opacity"}, where);
        obj.kind = SceneObject::Kind::Plane;
        obj.point = vec3_key(o, "point", where);
        obj.normal = vec3_key(o, "normal", where);
        Imath::V3d hint(0.0);
        if (o.contains("u_axis")) hint = vec3_key(o, "u_axis", where);
        if (!make_plane_axes(obj.normal, hint, obj.u_axis, obj.v_axis))
            throw Error(
                json_path(where, o.contains("u_axis") ? "u_axis" : "normal"),
                o.contains("u_axis") ? "must not be parallel to the normal" : "must not be zero");
        if (o.contains("texture") == o.contains("color"))
            throw Error(where, "give exactly one of texture or color");
        if (o.contains("texture"))
            obj.texture = parse_texture(o.at("texture"), json_path(where, "texture"));
        else
            obj.texture.color = colour_key(o, "color", where);
        obj.opacity = opacity_key(o, where);
    } else if (type == "sphere") {
        json_check_keys(o, {"type", "name", "center", "radius", "color", "opacity"}, where);
        obj.kind = SceneObject::Kind::Sphere;
        obj.center = vec3_key(o, "center", where);
        obj.radius = positive(o, "radius", where);
        obj.color = colour_key(o, "color", where);
        obj.opacity = opacity_key(o, where);
    } else if (type == "box" || type == "volume") {
        bool volume = type == "volume";
        if (volume)
            json_check_keys(o, {"type", "name", "min", "max", "z0", "z1", "density", "color"},
                            where);
        else
            json_check_keys(o, {"type", "name", "min", "max", "color", "opacity"}, where);
        obj.kind = volume ? SceneObject::Kind::Volume : SceneObject::Kind::Box;
        bool slab = volume && (o.contains("z0") || o.contains("z1"));
        if (slab) {
            if (o.contains("min") || o.contains("max"))
                throw Error(where, "give either min and max, or z0 and z1 (a z-slab)");
            double inf = std::numeric_limits<double>::infinity();
            obj.min = Imath::V3d(-inf, -inf, json_number(o, "z0", where));
            obj.max = Imath::V3d(inf, inf, json_number(o, "z1", where));
            if (!(obj.max.z > obj.min.z)) throw Error(json_path(where, "z1"), "must be > z0");
        } else {
            obj.min = vec3_key(o, "min", where);
            obj.max = vec3_key(o, "max", where);
            for (int i = 0; i < 3; ++i)
                if (!(obj.max[i] > obj.min[i]))
                    throw Error(json_path(where, "max"), "must be > min in every component");
        }
        obj.color = colour_key(o, "color", where);
        if (volume) {
            obj.density = json_number(o, "density", where);
            if (obj.density < 0) throw Error(json_path(where, "density"), "must be >= 0");
            obj.opacity = 0;
        } else {
            obj.opacity = opacity_key(o, where);
        }
    } else {
        throw Error(json_path(where, "type"),
                    "unknown object type '" + type + "' (plane, sphere, box, volume)");
    }
    return obj;
}

}  // namespace

Scene parse_scene(const json& j, const std::string& where) {
    json_check_keys(j, {"name", "objects"}, where);
    Scene scene;
    scene.name = json_string_or(j, "name", "", where);
    const json& objs = member(j, "objects", where);
    std::string wo = json_path(where, "objects");
    if (!objs.is_array()) throw Error(wo, "must be an array");
    for (size_t i = 0; i < objs.size(); ++i)
        scene.objects.push_back(
            parse_object(objs[i], json_path(where, "objects[" + std::to_string(i) + "]")));
    return scene;
}

Scene parse_scene_text(std::string_view text, const std::string& where) {
    return parse_scene(parse_json_text(text, where), where);
}

Scene load_scene(const std::string& path) { return parse_scene(load_json_file(path), path + ":"); }

}  // namespace multirig

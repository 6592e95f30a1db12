import bpy, math, sys, os
out = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene

def mat(name, color, metallic=0.0, roughness=0.5, transmission=0.0):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*color, 1.0)
    p.inputs["Metallic"].default_value = metallic
    p.inputs["Roughness"].default_value = roughness
    p.inputs["Transmission"].default_value = transmission
    p.inputs["IOR"].default_value = 1.45
    return m

floor_m = mat("Floor", (0.6, 0.6, 0.55), roughness=0.9)
red = mat("Red plastic", (0.8, 0.08, 0.05), roughness=0.3)
gold = mat("Gold.001", (1.0, 0.75, 0.3), metallic=1.0, roughness=0.2)
glass = mat("Glass", (0.95, 0.95, 1.0), roughness=0.05, transmission=1.0)

bpy.ops.mesh.primitive_plane_add(size=12, location=(0, 0, 0))
floor = bpy.context.active_object
floor.name = "Floor"
floor.data.materials.append(floor_m)

bpy.ops.mesh.primitive_cube_add(size=1.4, location=(-1.6, 0.4, 0.7), rotation=(0, 0, math.radians(30)))
cube = bpy.context.active_object
cube.name = "Cube"
cube.data.materials.append(red)

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.8, location=(0.6, -0.6, 0.8), segments=48, ring_count=24)
sphere = bpy.context.active_object
sphere.name = "Glass sphere"
bpy.ops.object.shade_smooth()
sphere.data.materials.append(glass)

bpy.ops.mesh.primitive_monkey_add(size=1.0, location=(2.2, 1.2, 0.75), rotation=(0, 0, math.radians(-20)))
monkey = bpy.context.active_object
monkey.name = "Suzanne"
bpy.ops.object.shade_smooth()
monkey.data.materials.append(gold)
# A linked duplicate: the same mesh data, so the exporter writes one mesh and two nodes.
twin = monkey.copy()
twin.name = "Suzanne twin"
twin.location = (-0.4, 2.6, 0.75)
twin.rotation_euler = (0, 0, math.radians(40))
twin.scale = (0.7, 0.7, 0.7)
scene.collection.objects.link(twin)

cam_data = bpy.data.cameras.new("Camera")
cam_data.lens = 35
cam = bpy.data.objects.new("Camera", cam_data)
scene.collection.objects.link(cam)
cam.location = (6.5, -6.0, 4.2)
direction = (0.2 - cam.location[0], 0.6 - cam.location[1], 0.6 - cam.location[2])
import mathutils
cam.rotation_euler = mathutils.Vector(direction).to_track_quat('-Z', 'Y').to_euler()
scene.camera = cam

light_data = bpy.data.lights.new("Key", type='POINT')
light_data.energy = 0.35
light = bpy.data.objects.new("Key", light_data)
light.location = (3.0, -2.0, 5.0)
scene.collection.objects.link(light)
sun_data = bpy.data.lights.new("Sun", type='SUN')
sun_data.energy = 0.0012
sun = bpy.data.objects.new("Sun", sun_data)
sun.rotation_euler = (math.radians(50), 0, math.radians(-40))
scene.collection.objects.link(sun)
spot_data = bpy.data.lights.new("Spot", type='SPOT')
spot_data.energy = 0.5
spot_data.spot_size = math.radians(40)
spot_data.spot_blend = 0.3
spot = bpy.data.objects.new("Spot", spot_data)
spot.location = (-3.0, -3.0, 4.0)
spot.rotation_euler = mathutils.Vector((1.5, 3.2, -3.5)).to_track_quat('-Z', 'Y').to_euler()
scene.collection.objects.link(spot)

scene.render.resolution_x = 320
scene.render.resolution_y = 180
scene.render.resolution_percentage = 100

bpy.ops.export_scene.gltf(filepath=os.path.join(out, "blender_scene.glb"), export_format='GLB',
                          export_cameras=True, export_lights=True, export_apply=False)
# The same without the floor, for the silhouette test.
for o in scene.objects:
    o.select_set(o.name != "Floor")
bpy.ops.export_scene.gltf(filepath=os.path.join(out, "blender_objects.glb"), export_format='GLB',
                          export_cameras=True, export_lights=True, export_apply=False, use_selection=True)

# The exporter's own idea of the scene's silhouette: Blender's render of every object flat white
# on black, one sample, no filter.
scene.render.engine = 'BLENDER_WORKBENCH'
scene.display.shading.light = 'FLAT'
scene.display.shading.color_type = 'SINGLE'
scene.display.shading.single_color = (1, 1, 1)
scene.display.render_aa = 'OFF'
scene.render.filter_size = 0.0
scene.world = bpy.data.worlds.new("W")
scene.world.color = (0, 0, 0)
scene.display.shading.background_type = 'WORLD' if hasattr(scene.display.shading, 'background_type') else 'THEME'
scene.render.film_transparent = True
scene.view_settings.view_transform = 'Standard'
scene.render.image_settings.file_format = 'PNG'
scene.render.image_settings.color_mode = 'RGBA'
# The floor fills the lower frame: the silhouette of the objects on it is what is compared.
floor.hide_render = True
scene.render.filepath = os.path.join(out, "blender_silhouette.png")
bpy.ops.render.render(write_still=True)

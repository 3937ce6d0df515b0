"""Python client for heatgeo, the geodesic distance service.

    import heatgeo
    client = heatgeo.Client("http://127.0.0.1:8080")
    mesh = client.upload("bunny.off")
    d = client.distance(mesh.id, [0])          # one distance per vertex
    print(max(x for x in d if x != float("inf")))

Only the standard library is needed; with numpy installed, binary transfers
return numpy arrays.
"""

from ._client import ApiError, Client, Mesh, Position, SurfacePoint

__all__ = ["ApiError", "Client", "Mesh", "Position", "SurfacePoint"]
__version__ = "0.1.0"

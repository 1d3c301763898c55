using System.Globalization;
using ClumsyCore;

namespace Clumsy.Vda5050;

/// <summary>
/// What a vehicle can do with an order, for the checks of §6.6.4.2 (an order with actions it
/// cannot perform or fields it cannot use is refused with <c>orderError</c>) and for node
/// traversal (§6.10.2). Lengths in metres, angles in radians, as in the messages.
/// </summary>
/// <remarks>
/// <para>A Clumsy vehicle drives from node to node along the edge's NURBS <c>trajectory</c> when it
/// has one (degree 1–3, starting and ending within the nodes' deviation), else straight, forwards or
/// (edge orientation π, tangential) backwards; it does not turn on the spot. So it needs every node's
/// <c>nodePosition</c> on its own map, refuses a trajectory it cannot follow, a straight edge of zero
/// length, a global orientation on a trajectory, and a node <c>theta</c> it cannot arrive with.</para>
/// <para><b>Threads.</b> Immutable; any thread.</para>
/// </remarks>
public sealed record VehicleCapabilities
{
    /// <summary>The map the vehicle is on; every node must be on it. Default <c>map</c>.</summary>
    public string MapId { get; init; } = "map";

    /// <summary>
    /// The version of that map, reported with it in the state's <c>maps</c> (§6.10.6), where it is the one
    /// map the vehicle has and is <c>ENABLED</c>. Default <c>1</c>.
    /// </summary>
    public string MapVersion { get; init; } = "1";

    /// <summary>
    /// The zone set the vehicle uses (§6.10.6 <c>zoneSetId</c>, reported in the state). Default null:
    /// it uses no zones, and an order that names a zone set is refused with <c>orderError</c>
    /// (§6.10.6: the order's zoneSetId "Shall be the same as the one used in the order, otherwise the
    /// AGV is to reject the order"; §6.1.1: a field the vehicle cannot process is not ignored).
    /// </summary>
    public string? ZoneSetId { get; init; }

    /// <summary>
    /// The vehicle's height with its load, m, for an edge's <c>maxHeight</c> (§6.6.6): an edge lower
    /// than this is refused with <c>orderError</c>. Default null: the vehicle's
    /// <see cref="Vda5050VehicleOptions.Height"/>.
    /// </summary>
    public double? Height { get; init; }

    /// <summary>The vehicle's own position tolerance, used where a node's <c>allowedDeviationXY</c> is 0 or absent, m. Default 0.05.</summary>
    public double DefaultDeviationXY { get; init; } = 0.05;

    /// <summary>The vehicle's own orientation tolerance, used where a node's <c>allowedDeviationTheta</c> is 0 or absent, rad. Default 0.1.</summary>
    public double DefaultDeviationTheta { get; init; } = 0.1;

    /// <summary>Node action types the vehicle performs. Default: the simulated <c>wait</c> (parameter <c>duration</c>, s), <c>pick</c> and <c>drop</c>; an order with any other node action is refused.</summary>
    public IReadOnlySet<string> NodeActionTypes { get; init; } = OrderActionRunner.Types;

    /// <summary>
    /// Edge action types the vehicle performs: triggered when it enters the edge and ended when it
    /// leaves it (§6.7, §6.10.2). Default: the same simulated <c>wait</c>, <c>pick</c> and
    /// <c>drop</c> as on nodes; an order with any other edge action is refused.
    /// </summary>
    /// <remarks>
    /// <c>pick</c> and <c>drop</c> are predefined with the scope edge (§6.8.1: "If on an edge, the
    /// vehicle can use its sensing device to detect the position for picking"); <c>wait</c> is this
    /// vehicle's own action, which the text allows (§6.8). With blockingType SOFT or HARD the vehicle
    /// performs them standing at the start of the edge, then drives it; with NONE they run while it
    /// drives, and one still running when the end node is traversed is finished there (a pick or drop
    /// is then done, its load changed). <c>waitForTrigger</c>, which the text allows on nodes only,
    /// is not among them.
    /// </remarks>
    public IReadOnlySet<string> EdgeActionTypes { get; init; } = OrderActionRunner.Types;

    /// <summary>Whether the pose is within a node's deviation (§6.10.2): distance within <c>allowedDeviationXY</c>, and, when the node has a <c>theta</c>, the heading within <c>allowedDeviationTheta</c> of it; the vehicle's own tolerances where those are 0 or absent.</summary>
    /// <param name="node">The node's position.</param>
    /// <param name="pose">The vehicle's pose, m and rad.</param>
    /// <returns>True when the node counts as reached.</returns>
    public bool IsWithin(NodePosition node, VehiclePose pose)
    {
        ArgumentNullException.ThrowIfNull(node);
        if (node.MapId != pose.MapId)
        {
            return false;
        }

        double xy = node.AllowedDeviationXY is > 0 and double d ? d : DefaultDeviationXY;
        double dx = pose.X - node.X;
        double dy = pose.Y - node.Y;
        if ((dx * dx) + (dy * dy) > xy * xy)
        {
            return false;
        }

        return node.Theta is not double theta || Math.Abs(Units.AngleDifference(pose.Theta, theta)) <= ThetaTolerance(node);
    }

    /// <summary>The orientation tolerance at a node, rad.</summary>
    internal double ThetaTolerance(NodePosition node) => node.AllowedDeviationTheta is > 0 and double t ? t : DefaultDeviationTheta;

    /// <summary>
    /// The checks of §6.6.4.2 on the nodes and edges this vehicle would take over: its zone set (or
    /// none), positions on its map, trajectories it can follow, no zero-length straight edges, an edge
    /// orientation it can drive, node orientations it arrives with, a positive maxSpeed, a maxHeight it
    /// fits under, only action types it performs, and no optional edge field it cannot act on (§6.1.1).
    /// </summary>
    /// <param name="order">A structurally valid order (<see cref="OrderValidator"/>).</param>
    /// <param name="skipFirstNode">True for an update: its first node is the stitching node, whose content the vehicle keeps from before.</param>
    /// <returns>Every <c>orderError</c>; empty when the vehicle can perform the order.</returns>
    public IReadOnlyList<Vda5050Error> Check(Order order, bool skipFirstNode)
    {
        ArgumentNullException.ThrowIfNull(order);
        var errors = new List<Vda5050Error>();
        void Fail(string text, params Reference[] refs) => errors.Add(ErrorFactory.ForOrder(ErrorTypes.OrderError, order, text, refs));

        if (!string.IsNullOrEmpty(order.ZoneSetId) && order.ZoneSetId != ZoneSetId)
        {
            Fail(
                ZoneSetId is null
                    ? $"The order uses zone set {order.ZoneSetId}; this vehicle uses no zones."
                    : $"The order uses zone set {order.ZoneSetId}; this vehicle uses zone set {ZoneSetId}.",
                new Reference("zoneSetId", order.ZoneSetId),
                new Reference("field", "zoneSetId"));
        }

        for (int i = skipFirstNode ? 1 : 0; i < order.Nodes.Count; i++)
        {
            Node n = order.Nodes[i];
            var where = new Reference("nodeId", n.NodeId);
            if (n.NodePosition is null)
            {
                Fail($"Node {n.NodeId} has no nodePosition; this vehicle drives to node positions.", where, new Reference("field", "nodePosition"));
            }
            else if (n.NodePosition.MapId != MapId)
            {
                Fail($"Node {n.NodeId} is on map {n.NodePosition.MapId}; this vehicle has only map {MapId}.", where, new Reference("mapId", n.NodePosition.MapId));
            }

            foreach (VdaAction a in n.Actions.Where(a => !NodeActionTypes.Contains(a.ActionType)))
            {
                Fail($"Node {n.NodeId} has action {a.ActionId} of type {a.ActionType}, which this vehicle does not perform on nodes.", where, new Reference("actionId", a.ActionId), new Reference("actionType", a.ActionType));
            }

            foreach (VdaAction a in n.Actions.Where(a => a.ActionType == "wait" && NodeActionTypes.Contains("wait") && OrderActionRunner.WaitDuration(a) is null))
            {
                Fail($"Action {a.ActionId} (wait) on node {n.NodeId} needs a parameter duration: a positive number of seconds.", where, new Reference("actionId", a.ActionId), new Reference("field", "duration"));
            }
        }

        for (int i = 0; i < order.Edges.Count; i++)
        {
            Edge e = order.Edges[i];
            var where = new Reference("edgeId", e.EdgeId);
            foreach (VdaAction a in e.Actions.Where(a => !EdgeActionTypes.Contains(a.ActionType)))
            {
                Fail($"Edge {e.EdgeId} has action {a.ActionId} of type {a.ActionType}, which this vehicle does not perform on edges.", where, new Reference("actionId", a.ActionId), new Reference("actionType", a.ActionType));
            }

            foreach (VdaAction a in e.Actions.Where(a => a.ActionType == "wait" && EdgeActionTypes.Contains("wait") && OrderActionRunner.WaitDuration(a) is null))
            {
                Fail($"Action {a.ActionId} (wait) on edge {e.EdgeId} needs a parameter duration: a positive number of seconds.", where, new Reference("actionId", a.ActionId), new Reference("field", "duration"));
            }

            if (Height is double height && e.MaxHeight is double maxHeight && maxHeight < height)
            {
                Fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} allows a height of {maxHeight} m; this vehicle is {height:0.###} m high."), where, new Reference("field", "maxHeight"));
            }

            if (e.MaxSpeed is <= 0)
            {
                Fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} has maxSpeed {e.MaxSpeed} m/s; the vehicle cannot drive it."), where, new Reference("field", "maxSpeed"));
            }

            CheckUnsupportedEdgeFields(e, where, (text, refs) => Fail(text, refs));

            NodePosition? from = order.Nodes[i].NodePosition;
            NodePosition? to = order.Nodes[i + 1].NodePosition;
            if (from is null || to is null)
            {
                continue; // reported above (or, for the stitching node, kept from before and checked then)
            }

            if (e.Trajectory is { } trajectory)
            {
                CheckTrajectory(order, i, trajectory, from, to, (text, refs) => Fail(text, refs));
                continue;
            }

            EdgeGeometry g = EdgeGeometry.Of(from, to);
            if (g.Length < 1e-3)
            {
                Fail($"Edge {e.EdgeId} joins two nodes at the same position; this vehicle cannot turn on the spot.", where);
                continue;
            }

            bool? reverse = DrivesReversed(e, g.Direction);
            if (reverse is null)
            {
                Fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} asks for orientation {e.Orientation} rad ({e.OrientationType ?? "TANGENTIAL"}); this vehicle drives along the edge, forwards or backwards only."), where, new Reference("field", "orientation"));
                continue;
            }

            if (to.Theta is double theta)
            {
                double arriving = g.Direction + (reverse.Value ? Math.PI : 0);
                if (Math.Abs(Units.AngleDifference(arriving, theta)) > ThetaTolerance(to))
                {
                    Fail(string.Create(CultureInfo.InvariantCulture, $"Node {order.Nodes[i + 1].NodeId} wants theta {theta:0.###} rad, but arriving over edge {e.EdgeId} the vehicle heads {Units.NormalizeAngle(arriving):0.###} rad and it cannot turn on the spot."), new Reference("nodeId", order.Nodes[i + 1].NodeId), where);
                }
            }
        }

        return errors;
    }

    /// <summary>
    /// §6.1.1: an optional field the vehicle receives it must act on, or refuse the order naming it. This
    /// vehicle cannot set its load handling device's height (<c>minHeight</c>), takes no junction
    /// directions (<c>direction</c>, for line-guided vehicles; it navigates freely), and steers its body
    /// along its path, turning as it takes up an edge, so it can promise neither no rotation
    /// (<c>rotationAllowed: false</c>) nor a rotation speed limit (<c>maxRotationSpeed</c>). It acts on
    /// the rest: <c>rotationAllowed: true</c> asks nothing, <c>length</c> is what it measures itself, and a
    /// <c>corridor</c> only allows deviating from the path, which it never does.
    /// </summary>
    private static void CheckUnsupportedEdgeFields(Edge e, Reference where, Action<string, Reference[]> fail)
    {
        if (e.MinHeight is double minHeight)
        {
            fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} sets minHeight {minHeight} m for the load handling device; this vehicle cannot set the height of a load handling device."), [where, new Reference("field", "minHeight")]);
        }

        if (!string.IsNullOrEmpty(e.Direction))
        {
            fail($"Edge {e.EdgeId} sets direction {e.Direction}, a junction direction for line-guided vehicles; this vehicle navigates freely and takes none.", [where, new Reference("field", "direction")]);
        }

        if (e.RotationAllowed == false)
        {
            fail($"Edge {e.EdgeId} allows no rotation; this vehicle steers its body along its path and turns as it takes up an edge.", [where, new Reference("field", "rotationAllowed")]);
        }

        if (e.MaxRotationSpeed is double maxRotation)
        {
            fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} limits the rotation speed to {maxRotation} rad/s; this vehicle cannot keep to a rotation speed limit."), [where, new Reference("field", "maxRotationSpeed")]);
        }
    }

    /// <summary>
    /// The checks of an edge with a trajectory: one this vehicle can follow, from its start node to its
    /// end node (within their deviation), along it (tangential orientation only), arriving with the
    /// end node's theta if it has one.
    /// </summary>
    private void CheckTrajectory(Order order, int i, Trajectory trajectory, NodePosition from, NodePosition to, Action<string, Reference[]> fail)
    {
        Edge e = order.Edges[i];
        var where = new Reference("edgeId", e.EdgeId);
        var field = new Reference("field", "trajectory");
        AgvPath path;
        try
        {
            path = EdgeTrajectory.ToPath(trajectory);
        }
        catch (ArgumentException ex)
        {
            fail($"Edge {e.EdgeId} has a trajectory this vehicle cannot follow: {ex.Message}.", [where, field]);
            return;
        }

        foreach ((NodePosition node, (double X, double Y) end, string which, string nodeId) in new[]
        {
            (from, path.Start, "starts", order.Nodes[i].NodeId),
            (to, path.End, "ends", order.Nodes[i + 1].NodeId),
        })
        {
            double dx = Units.ToMetres(end.X) - node.X;
            double dy = Units.ToMetres(end.Y) - node.Y;
            double gap = Math.Sqrt((dx * dx) + (dy * dy));
            double allowed = node.AllowedDeviationXY is > 0 and double d ? d : DefaultDeviationXY;
            if (gap > allowed)
            {
                fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId}'s trajectory {which} at ({Units.ToMetres(end.X):0.###}, {Units.ToMetres(end.Y):0.###}) m, {gap:0.###} m from node {nodeId}, more than its allowed deviation of {allowed:0.###} m."), [where, field, new Reference("nodeId", nodeId)]);
            }
        }

        bool reverse;
        if (e.Orientation is not double o)
        {
            reverse = false;
        }
        else if (e.OrientationType == "GLOBAL")
        {
            fail($"Edge {e.EdgeId} asks for a GLOBAL orientation on a trajectory; this vehicle heads along its path, forwards or backwards.", [where, new Reference("field", "orientation")]);
            return;
        }
        else if (DrivesReversed(e, 0) is bool r)
        {
            reverse = r;
        }
        else
        {
            fail(string.Create(CultureInfo.InvariantCulture, $"Edge {e.EdgeId} asks for orientation {o} rad (TANGENTIAL); this vehicle drives along the edge, forwards or backwards only."), [where, new Reference("field", "orientation")]);
            return;
        }

        if (to.Theta is double theta)
        {
            double arriving = path.Segments[^1].EndHeading + (reverse ? Math.PI : 0);
            if (Math.Abs(Units.AngleDifference(arriving, theta)) > ThetaTolerance(to))
            {
                fail(string.Create(CultureInfo.InvariantCulture, $"Node {order.Nodes[i + 1].NodeId} wants theta {theta:0.###} rad, but arriving over edge {e.EdgeId}'s trajectory the vehicle heads {Units.NormalizeAngle(arriving):0.###} rad and it cannot turn on the spot."), [new Reference("nodeId", order.Nodes[i + 1].NodeId), where]);
            }
        }
    }

    /// <summary>Whether an edge is driven backwards (tangential orientation π, or a global one opposite to the edge); null when the orientation cannot be driven.</summary>
    internal static bool? DrivesReversed(Edge edge, double direction)
    {
        if (edge.Orientation is not double o)
        {
            return false;
        }

        const double Tolerance = 1e-3;
        double relative = edge.OrientationType == "GLOBAL" ? Units.AngleDifference(o, direction) : Units.NormalizeAngle(o);
        return Math.Abs(relative) <= Tolerance ? false
            : Math.Abs(Math.Abs(relative) - Math.PI) <= Tolerance ? true
            : null;
    }
}

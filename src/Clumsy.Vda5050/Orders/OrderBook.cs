using System.Globalization;

namespace Clumsy.Vda5050;

/// <summary>
/// The order a vehicle holds and the process of accepting an order or an order update (§6.6.2,
/// Figure 8): (1) valid? else <c>validationError</c>; (2) a new orderId? then (3) refused with
/// <c>orderError</c> while an order still runs or waits for an update, (4) refused with
/// <c>orderError</c> unless the vehicle is within the first node's deviation, otherwise the old
/// states are dropped and the new order taken over; an update of the current order is (5) refused
/// with <c>orderUpdateError</c> when its orderUpdateId is lower, (6) ignored when it is the same,
/// and otherwise taken over only as a continuation: (7) of the running order from its decision
/// point (the last base node; the horizon is replaced), or (8) of the completed order from
/// <c>lastNodeId</c>/<c>lastNodeSequenceId</c>. Orders the vehicle cannot perform are refused with
/// <c>orderError</c> (<see cref="VehicleCapabilities.Check"/>).
/// </summary>
/// <remarks>
/// <para>The first node of a new order is reached when the order is accepted (the vehicle is
/// within its deviation), so it becomes <see cref="LastNodeId"/> at once; the nodes and edges not
/// yet traversed are <see cref="Nodes"/> and <see cref="Edges"/>, base then horizon.</para>
/// <para><b>Threads.</b> Not thread-safe: one owner (a <c>Vda5050Vehicle</c> under its lock).</para>
/// </remarks>
public sealed class OrderBook
{
    private readonly List<Node> _nodes = [];
    private readonly List<Edge> _edges = [];

    /// <summary>Creates an empty book: no order.</summary>
    /// <param name="capabilities">What the vehicle can do.</param>
    public OrderBook(VehicleCapabilities capabilities)
    {
        ArgumentNullException.ThrowIfNull(capabilities);
        Capabilities = capabilities;
    }

    /// <summary>What the vehicle can do.</summary>
    public VehicleCapabilities Capabilities { get; }

    /// <summary>The current or last order's id; "" before the first.</summary>
    public string OrderId { get; private set; } = "";

    /// <summary>The last accepted orderUpdateId; 0 before the first.</summary>
    public long OrderUpdateId { get; private set; }

    /// <summary>The last node traversed; null before the first order.</summary>
    public Node? LastNode { get; private set; }

    /// <summary>The last node traversed, "" when none.</summary>
    public string LastNodeId => LastNode?.NodeId ?? "";

    /// <summary>The sequence id of the last node traversed, 0 when none.</summary>
    public long LastNodeSequenceId => LastNode?.SequenceId ?? 0;

    /// <summary>The nodes still to traverse, base then horizon.</summary>
    public IReadOnlyList<Node> Nodes => _nodes;

    /// <summary>The edges still to traverse, base then horizon.</summary>
    public IReadOnlyList<Edge> Edges => _edges;

    /// <summary>Whether the last order was cancelled (and nothing accepted since).</summary>
    public bool Cancelled { get; private set; }

    /// <summary>The next released edge to drive and the node it ends at; null when the base is done (stop at the decision point).</summary>
    public (Edge Edge, Node From, Node To)? NextReleasedEdge =>
        _edges.Count > 0 && _edges[0].Released && _nodes[0].Released && LastNode is not null ? (_edges[0], LastNode, _nodes[0]) : null;

    /// <summary>Whether the vehicle still executes an order or waits for an update (Figure 8, (3)): nodes left, or actions that are neither FINISHED nor FAILED.</summary>
    /// <param name="actionsUnfinished">Whether any action state is neither FINISHED nor FAILED.</param>
    /// <returns>True while an order runs.</returns>
    public bool IsActive(bool actionsUnfinished) => _nodes.Count > 0 || actionsUnfinished;

    /// <summary>Decides on a received order and, when it is accepted, takes it over.</summary>
    /// <param name="order">The order (it passed the schema).</param>
    /// <param name="pose">Where the vehicle is now.</param>
    /// <param name="actionsUnfinished">Whether any action state is neither FINISHED nor FAILED.</param>
    /// <returns>The decision.</returns>
    public OrderDecision Receive(Order order, VehiclePose pose, bool actionsUnfinished)
    {
        ArgumentNullException.ThrowIfNull(order);
        IReadOnlyList<Vda5050Error> invalid = OrderValidator.Validate(order);
        if (invalid.Count > 0)
        {
            return Reject(invalid);
        }

        if (order.OrderId != OrderId)
        {
            if (IsActive(actionsUnfinished))
            {
                return Reject(ErrorTypes.OrderError, order, $"Order {OrderId} is still running (or waits for an update); a new order {order.OrderId} is refused until it is finished or cancelled.");
            }

            IReadOnlyList<Vda5050Error> cannot = Capabilities.Check(order, skipFirstNode: false);
            if (cannot.Count > 0)
            {
                return Reject(cannot);
            }

            Node first = order.Nodes[0];
            if (!Capabilities.IsWithin(first.NodePosition!, pose))
            {
                return Reject(ErrorTypes.OrderError, order, Inv($"The first node {first.NodeId} at ({first.NodePosition!.X:0.###}, {first.NodePosition.Y:0.###}) m is not within its deviation of the vehicle at ({pose.X:0.###}, {pose.Y:0.###}) m, {pose.Theta:0.###} rad: it is not trivially reachable."), new Reference("nodeId", first.NodeId));
            }

            OrderId = order.OrderId;
            OrderUpdateId = order.OrderUpdateId;
            Cancelled = false;
            _nodes.Clear();
            _edges.Clear();
            LastNode = first;
            _nodes.AddRange(order.Nodes.Skip(1));
            _edges.AddRange(order.Edges);
            return new OrderDecision(OrderOutcome.Accepted, []);
        }

        if (order.OrderUpdateId < OrderUpdateId)
        {
            return Reject(ErrorTypes.OrderUpdateError, order, Inv($"orderUpdateId {order.OrderUpdateId} of order {order.OrderId} is older than the update {OrderUpdateId} the vehicle holds; the vehicle goes on with that."));
        }

        if (order.OrderUpdateId == OrderUpdateId)
        {
            return new OrderDecision(OrderOutcome.Ignored, []);
        }

        Node stitch = order.Nodes[0];
        bool running = IsActive(actionsUnfinished);
        Node? decisionPoint = running ? (_nodes.LastOrDefault(n => n.Released) ?? LastNode) : LastNode;
        if (decisionPoint is null || stitch.NodeId != decisionPoint.NodeId || stitch.SequenceId != decisionPoint.SequenceId)
        {
            string expected = decisionPoint is null ? "none" : Inv($"{decisionPoint.NodeId} (sequenceId {decisionPoint.SequenceId})");
            return Reject(ErrorTypes.OrderUpdateError, order, Inv($"Update {order.OrderUpdateId} of order {order.OrderId} starts at node {stitch.NodeId} (sequenceId {stitch.SequenceId}), but it must continue from {(running ? "the decision point" : "the last node traversed")} {expected}."), new Reference("nodeId", stitch.NodeId));
        }

        IReadOnlyList<Vda5050Error> cannotUpdate = Capabilities.Check(WithStitch(order, decisionPoint), skipFirstNode: true);
        if (cannotUpdate.Count > 0)
        {
            return Reject(cannotUpdate);
        }

        // Drop the horizon; the stitching node keeps its first content (§6.6.2), the rest is appended.
        int firstHorizon = _nodes.FindIndex(n => !n.Released);
        if (firstHorizon >= 0)
        {
            _nodes.RemoveRange(firstHorizon, _nodes.Count - firstHorizon);
        }

        _edges.RemoveAll(e => !e.Released);
        _nodes.AddRange(order.Nodes.Skip(1));
        _edges.AddRange(order.Edges);
        OrderUpdateId = order.OrderUpdateId;
        Cancelled = false;
        return new OrderDecision(OrderOutcome.Updated, []);
    }

    /// <summary>Marks the next node as traversed (§6.10.2): the edge leading to it and the node leave the lists, and it becomes the last node.</summary>
    /// <returns>The node traversed.</returns>
    /// <exception cref="InvalidOperationException">There is no released node left to traverse.</exception>
    public Node TraverseNext()
    {
        if (_nodes.Count == 0 || !_nodes[0].Released)
        {
            throw new InvalidOperationException("There is no released node left to traverse.");
        }

        Node n = _nodes[0];
        _nodes.RemoveAt(0);
        if (_edges.Count > 0 && _edges[0].EndNodeId == n.NodeId)
        {
            _edges.RemoveAt(0);
        }

        LastNode = n;
        return n;
    }

    /// <summary>Cancels the order (§6.6.3): the nodes and edges left are dropped; orderId and orderUpdateId are kept.</summary>
    public void Cancel()
    {
        _nodes.Clear();
        _edges.Clear();
        Cancelled = true;
    }

    /// <summary>The order with its first node replaced by the stitching node the vehicle already holds.</summary>
    private static Order WithStitch(Order order, Node held)
    {
        var copy = new Order { HeaderId = order.HeaderId, OrderId = order.OrderId, OrderUpdateId = order.OrderUpdateId, Nodes = [held, .. order.Nodes.Skip(1)], Edges = order.Edges };
        return copy;
    }

    private static OrderDecision Reject(IReadOnlyList<Vda5050Error> errors) => new(OrderOutcome.Rejected, errors);

    private static OrderDecision Reject(string type, Order order, string text, params Reference[] refs) => Reject([ErrorFactory.ForOrder(type, order, text, refs)]);

    private static string Inv(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}

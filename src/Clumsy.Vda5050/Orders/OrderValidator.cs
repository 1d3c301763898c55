using System.Globalization;

namespace Clumsy.Vda5050;

/// <summary>
/// The structural rules of an order (§6.6.1, §6.6.2) beyond its schema: at least one node; one
/// edge fewer than nodes; edge i joins node i to node i+1 (<c>startNodeId</c>/<c>endNodeId</c>);
/// sequenceIds even for nodes, odd for edges, each one more than the one before; the first node
/// released; released base first, then horizon (nothing released after something unreleased; an
/// edge released only with both its nodes); actionIds unique. A violation is a
/// <c>validationError</c> (§6.6.4.1) naming the message and the node or edge.
/// </summary>
/// <remarks><b>Threads.</b> Pure; any thread. The order must not change while it is checked.</remarks>
public static class OrderValidator
{
    /// <summary>Checks an order's structure.</summary>
    /// <param name="order">An order that passed the schema.</param>
    /// <returns>Every violation found; empty when the order is well formed.</returns>
    public static IReadOnlyList<Vda5050Error> Validate(Order order)
    {
        ArgumentNullException.ThrowIfNull(order);
        var errors = new List<Vda5050Error>();
        void Fail(string text, params Reference[] refs) => errors.Add(ErrorFactory.ForOrder(ErrorTypes.ValidationError, order, text, refs));

        IList<Node> nodes = order.Nodes;
        IList<Edge> edges = order.Edges;
        if (nodes.Count == 0)
        {
            Fail("The order has no node; a valid order has at least one.");
            return errors;
        }

        if (edges.Count != nodes.Count - 1)
        {
            Fail(Inv($"The order has {nodes.Count} nodes and {edges.Count} edges; it must have one edge fewer than nodes."));
            return errors;
        }

        for (int i = 0; i < edges.Count; i++)
        {
            Edge e = edges[i];
            if (e.StartNodeId != nodes[i].NodeId || e.EndNodeId != nodes[i + 1].NodeId)
            {
                Fail(Inv($"Edge {e.EdgeId} (edges[{i}]) runs from {e.StartNodeId} to {e.EndNodeId}, but it lies between nodes {nodes[i].NodeId} and {nodes[i + 1].NodeId}."), new Reference("edgeId", e.EdgeId));
            }
        }

        // The interleaved sequence n0 e0 n1 e1 …: parity, +1 steps, base then horizon.
        long first = nodes[0].SequenceId;
        if (first % 2 != 0)
        {
            Fail(Inv($"Node {nodes[0].NodeId} has sequenceId {first}; node sequenceIds are even."), new Reference("nodeId", nodes[0].NodeId));
        }

        if (!nodes[0].Released)
        {
            Fail(Inv($"The first node {nodes[0].NodeId} is not released; the base starts at the first node."), new Reference("nodeId", nodes[0].NodeId));
        }

        bool horizon = false;
        for (int k = 0; k < (2 * nodes.Count) - 1; k++)
        {
            bool isNode = k % 2 == 0;
            string key = isNode ? "nodeId" : "edgeId";
            string id = isNode ? nodes[k / 2].NodeId : edges[k / 2].EdgeId;
            long seq = isNode ? nodes[k / 2].SequenceId : edges[k / 2].SequenceId;
            bool released = isNode ? nodes[k / 2].Released : edges[k / 2].Released;
            if (k > 0 && seq != first + k)
            {
                Fail(Inv($"{(isNode ? "Node" : "Edge")} {id} has sequenceId {seq}; following sequenceId {first + k - 1} it must be {first + k}."), new Reference(key, id));
            }

            if (released && horizon)
            {
                Fail(Inv($"{(isNode ? "Node" : "Edge")} {id} is released after an unreleased node or edge; the base comes first, then the horizon."), new Reference(key, id));
            }

            horizon |= !released;
            if (!isNode && released && !nodes[(k / 2) + 1].Released)
            {
                Fail(Inv($"Edge {id} is released but its end node {nodes[(k / 2) + 1].NodeId} is not."), new Reference(key, id));
            }
        }

        var actionIds = new HashSet<string>(StringComparer.Ordinal);
        foreach ((VdaAction a, Reference where) in AllActions(order))
        {
            if (!actionIds.Add(a.ActionId))
            {
                Fail($"actionId {a.ActionId} is used more than once in the order; actionIds are unique.", new Reference("actionId", a.ActionId), where);
            }
        }

        return errors;
    }

    /// <summary>Every node and edge action of the order, with a reference to where it sits.</summary>
    internal static IEnumerable<(VdaAction Action, Reference Where)> AllActions(Order order)
    {
        foreach (Node n in order.Nodes)
        {
            foreach (VdaAction a in n.Actions)
            {
                yield return (a, new Reference("nodeId", n.NodeId));
            }
        }

        foreach (Edge e in order.Edges)
        {
            foreach (VdaAction a in e.Actions)
            {
                yield return (a, new Reference("edgeId", e.EdgeId));
            }
        }
    }

    private static string Inv(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}

namespace Clumsy.Vda5050.Tests;

/// <summary>§6.6.2 Figure 8: accepting orders and order updates, and §6.6.4 rejecting them.</summary>
public sealed class OrderBookTests
{
    private static readonly VehiclePose s_atOrigin = new(0, 0, 0, Orders.Map);

    private static OrderBook Book() => new(new VehicleCapabilities { MapId = Orders.Map });

    private static Vda5050Error Rejected(OrderDecision d, string type)
    {
        Assert.Equal(OrderOutcome.Rejected, d.Outcome);
        Vda5050Error e = Assert.Single(d.Errors);
        Assert.Equal(type, e.ErrorType);
        return e;
    }

    private static void DriveAll(OrderBook book)
    {
        while (book.NextReleasedEdge is not null)
        {
            book.TraverseNext();
        }
    }

    [Fact]
    public void NewOrder_FromWhereTheVehicleStands_IsAccepted_AndItsFirstNodeIsReached()
    {
        OrderBook book = Book();
        Order o = Orders.Line("o1", 0, 2, 0, (0, 0), (2, 0), (4, 0));
        Assert.Equal(OrderOutcome.Accepted, book.Receive(o, s_atOrigin, false).Outcome);
        Assert.Equal(("o1", 0L, "n0", 0L), (book.OrderId, book.OrderUpdateId, book.LastNodeId, book.LastNodeSequenceId));
        Assert.Equal(["n1", "n2"], book.Nodes.Select(n => n.NodeId));
        Assert.Equal(["e0", "e1"], book.Edges.Select(e => e.EdgeId));
        Assert.Equal("e0", book.NextReleasedEdge!.Value.Edge.EdgeId);
        Assert.True(book.IsActive(false));
    }

    [Fact]
    public void NewOrder_WhoseFirstNodeIsOutOfReach_IsAnOrderErrorNamingTheNode()
    {
        OrderBook book = Book();
        Order o = Orders.Line("o1", 0, (5, 5), (6, 5));
        o.HeaderId = 77;
        Vda5050Error e = Rejected(book.Receive(o, s_atOrigin, false), ErrorTypes.OrderError);
        Assert.Equal("n0", e.Ref("nodeId"));
        OrderValidationTests.AssertNamesOrder(e, o);
        Assert.Equal("", book.OrderId);
        Assert.Empty(book.Nodes);
    }

    [Fact]
    public void InvalidOrder_IsRejectedWithItsValidationErrors_AndNothingIsTakenOver()
    {
        OrderBook book = Book();
        Order o = Orders.Line("o1", 0, (0, 0), (1, 0));
        o.Edges[0].SequenceId = 2;
        Assert.Equal(ErrorTypes.ValidationError, Rejected(book.Receive(o, s_atOrigin, false), ErrorTypes.ValidationError).ErrorType);
        Assert.Equal("", book.OrderId);
    }

    [Fact]
    public void SameOrderIdAndUpdateId_IsIgnoredSilently()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        book.TraverseNext();
        OrderDecision d = book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        Assert.Equal(OrderOutcome.Ignored, d.Outcome);
        Assert.Empty(d.Errors);
        Assert.Equal("n1", book.LastNodeId); // the resent order did not restart anything
        Assert.Empty(book.Nodes);
    }

    [Fact]
    public void LowerOrderUpdateId_IsAnOrderUpdateError_AndTheOrderGoesOn()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 3, 2, 0, (0, 0), (2, 0), (4, 0)), s_atOrigin, false);
        Order stale = Orders.Line("o1", 2, (0, 0), (2, 0));
        stale.HeaderId = 9;
        Vda5050Error e = Rejected(book.Receive(stale, s_atOrigin, false), ErrorTypes.OrderUpdateError);
        OrderValidationTests.AssertNamesOrder(e, stale);
        Assert.Equal("2", e.Ref("orderUpdateId"));
        Assert.Equal(3, book.OrderUpdateId);
        Assert.Equal(["n1", "n2"], book.Nodes.Select(n => n.NodeId));
        Assert.Equal("e0", book.NextReleasedEdge!.Value.Edge.EdgeId);
    }

    [Fact]
    public void NewOrderId_WhileAnOrderRuns_IsAnOrderError_AfterItIsFinished_ItIsAccepted()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        Order next = Orders.Line("o2", 0, (2, 0), (4, 0));
        Vda5050Error e = Rejected(book.Receive(next, new VehiclePose(2, 0, 0, Orders.Map), false), ErrorTypes.OrderError);
        Assert.Equal("o2", e.Ref("orderId"));
        Assert.Equal("o1", book.OrderId);

        DriveAll(book);
        Assert.False(book.IsActive(false));
        Assert.True(book.IsActive(actionsUnfinished: true)); // an action still running keeps the order active
        Assert.Equal(OrderOutcome.Rejected, book.Receive(next, new VehiclePose(2, 0, 0, Orders.Map), true).Outcome);
        Assert.Equal(OrderOutcome.Accepted, book.Receive(next, new VehiclePose(2, 0, 0, Orders.Map), false).Outcome);
        Assert.Equal(("o2", "n0"), (book.OrderId, book.LastNodeId));
    }

    [Fact]
    public void Update_FromTheDecisionPoint_ExtendsTheBase_AndReplacesTheHorizon()
    {
        // Figure 5 / 6 of the protocol: f d g | b h, then g b h | i.
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, 3, 0, (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)), s_atOrigin, false);
        Assert.Equal(["n1", "n2", "n3", "n4"], book.Nodes.Select(n => n.NodeId));
        Assert.Equal([true, false, false], book.Nodes.Skip(1).Select(n => n.Released));
        book.TraverseNext(); // at n1, driving to n2 (the decision point)

        Order update = Orders.Line("o1", 1, 3, 2, (2, 0), (3, 0), (4, 0), (5, 0)); // n2 n3 n4 | n5
        Assert.Equal(OrderOutcome.Updated, book.Receive(update, new VehiclePose(1.5, 0, 0, Orders.Map), false).Outcome);
        Assert.Equal(1, book.OrderUpdateId);
        Assert.Equal(["n2", "n3", "n4", "n5"], book.Nodes.Select(n => n.NodeId));
        Assert.Equal([true, true, true, false], book.Nodes.Select(n => n.Released));
        Assert.Equal(["e1", "e2", "e3", "e4"], book.Edges.Select(e => e.EdgeId));
        Assert.Equal([true, true, true, false], book.Edges.Select(e => e.Released));
        Assert.Equal([4L, 6, 8, 10], book.Nodes.Select(n => n.SequenceId));

        DriveAll(book);
        Assert.Equal(("n4", 8L), (book.LastNodeId, book.LastNodeSequenceId)); // stopped at the last released node
        Assert.Equal(["n5"], book.Nodes.Select(n => n.NodeId));               // the horizon is still reported
        Assert.True(book.IsActive(false));                                     // waiting for an update
    }

    [Fact]
    public void Update_KeepsTheStitchingNodeAsFirstSent()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        Order update = Orders.Line("o1", 1, 2, 1, (2, 0), (4, 0));
        update.Nodes[0].NodePosition!.AllowedDeviationXY = 9;
        update.Nodes[0].NodeDescription = "changed";
        book.Receive(update, s_atOrigin, false);
        Node stitch = book.TraverseNext();
        Assert.Equal("n1", stitch.NodeId);
        Assert.Equal(0.1, stitch.NodePosition!.AllowedDeviationXY);
        Assert.Null(stitch.NodeDescription);
    }

    [Fact]
    public void Update_NotFromTheDecisionPoint_IsAnOrderUpdateError_AndTheOrderGoesOn()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, 2, 0, (0, 0), (2, 0), (4, 0)), s_atOrigin, false);
        Order wrong = Orders.Line("o1", 1, 2, 0, (0, 0), (2, 0), (4, 0)); // resends the old base from n0
        Vda5050Error e = Rejected(book.Receive(wrong, s_atOrigin, false), ErrorTypes.OrderUpdateError);
        Assert.Equal("n0", e.Ref("nodeId"));
        Assert.Contains("n1", e.ErrorDescription, StringComparison.Ordinal);
        Assert.Equal(0, book.OrderUpdateId);

        Order wrongSequence = Orders.Line("o1", 1, 2, 1, (2, 0), (4, 0));
        wrongSequence.Nodes[0].SequenceId = 6;
        wrongSequence.Edges[0].SequenceId = 7;
        wrongSequence.Nodes[1].SequenceId = 8;
        Rejected(book.Receive(wrongSequence, s_atOrigin, false), ErrorTypes.OrderUpdateError);
        Assert.Equal(["n1", "n2"], book.Nodes.Select(n => n.NodeId));
    }

    [Fact]
    public void Update_AfterTheOrderIsCompleted_ContinuesFromTheLastNode()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        DriveAll(book);
        Assert.False(book.IsActive(false));

        Rejected(book.Receive(Orders.Line("o1", 1, (0, 0), (2, 0)), s_atOrigin, false), ErrorTypes.OrderUpdateError);
        Assert.Equal(OrderOutcome.Updated, book.Receive(Orders.Line("o1", 1, 2, 1, (2, 0), (4, 0)), s_atOrigin, false).Outcome);
        Assert.Equal(["n2"], book.Nodes.Select(n => n.NodeId));
        Assert.Equal("e1", book.NextReleasedEdge!.Value.Edge.EdgeId);
        Assert.Equal("n1", book.NextReleasedEdge!.Value.From.NodeId);
    }

    [Fact]
    public void Update_TheVehicleCannotPerform_IsRefusedWithOrderError_AndTheOrderGoesOn()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 0, (0, 0), (2, 0)), s_atOrigin, false);
        Order update = Orders.Line("o1", 1, 2, 1, (2, 0), (4, 0));
        update.Edges[0].Trajectory = new Trajectory { KnotVector = [0, 0, 1, 1], ControlPoints = [new ControlPoint(), new ControlPoint { X = 4 }] };
        Assert.Equal("e1", Rejected(book.Receive(update, s_atOrigin, false), ErrorTypes.OrderError).Ref("edgeId"));
        Assert.Equal(0, book.OrderUpdateId);
        Assert.Equal(["n1"], book.Nodes.Select(n => n.NodeId));
    }

    [Fact]
    public void Cancel_KeepsTheIds_AndANewOrderFromWhereTheVehicleStoodIsAccepted()
    {
        OrderBook book = Book();
        book.Receive(Orders.Line("o1", 4, (0, 0), (2, 0), (4, 0)), s_atOrigin, false);
        book.Cancel();
        Assert.True(book.Cancelled);
        Assert.Equal(("o1", 4L, "n0"), (book.OrderId, book.OrderUpdateId, book.LastNodeId));
        Assert.Empty(book.Nodes);
        Assert.Empty(book.Edges);
        Assert.Null(book.NextReleasedEdge);
        Assert.False(book.IsActive(false));

        // §6.6.3.1: a temporary first node where the vehicle now stands (between nodes).
        Assert.Equal(OrderOutcome.Accepted, book.Receive(Orders.Line("o2", 0, (0.7, 0), (4, 0)), new VehiclePose(0.72, 0.01, 0, Orders.Map), false).Outcome);
        Assert.False(book.Cancelled);
    }

    [Fact]
    public void TraverseNext_WithNothingReleased_Throws()
    {
        OrderBook book = Book();
        Assert.Throws<InvalidOperationException>(() => book.TraverseNext());
        book.Receive(Orders.Line("o1", 0, 1, 0, (0, 0), (2, 0)), s_atOrigin, false);
        Assert.Null(book.NextReleasedEdge);
        Assert.Throws<InvalidOperationException>(() => book.TraverseNext());
    }
}

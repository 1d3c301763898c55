namespace Clumsy.Vda5050.Tests;

/// <summary>§6.6.4.2: orders the vehicle cannot perform are refused with orderError naming the field; §6.10.2 node deviation.</summary>
public sealed class CapabilityTests
{
    private static readonly VehicleCapabilities s_caps = new() { MapId = Orders.Map };

    private static Vda5050Error Single(Order order, bool skipFirst = false)
    {
        order.HeaderId = 5;
        Vda5050Error e = Assert.Single(s_caps.Check(order, skipFirst));
        Assert.Equal(ErrorTypes.OrderError, e.ErrorType);
        Assert.Equal(ErrorLevel.Warning, e.ErrorLevel);
        OrderValidationTests.AssertNamesOrder(e, order);
        return e;
    }

    [Fact]
    public void AStraightOrderOnTheVehiclesMap_IsFine()
    {
        Assert.Empty(s_caps.Check(Orders.Line("o", 0, (0, 0), (3, 0), (3, 4)), false));
    }

    [Fact]
    public void NodeWithoutPosition_IsAnOrderError()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0));
        o.Nodes[1].NodePosition = null;
        Vda5050Error e = Single(o);
        Assert.Equal(("n1", "nodePosition"), (e.Ref("nodeId"), e.Ref("field")));
    }

    [Fact]
    public void NodeOnAnotherMap_IsAnOrderError()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0));
        o.Nodes[1].NodePosition!.MapId = "floor2";
        Vda5050Error e = Single(o);
        Assert.Equal(("n1", "floor2"), (e.Ref("nodeId"), e.Ref("mapId")));
    }

    [Fact]
    public void AnOrderNamingAZoneSet_IsAnOrderError_ForAVehicleWithoutZones_OrWithAnotherSet()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0));
        o.ZoneSetId = "hall3";
        Vda5050Error e = Single(o); // §6.10.6: "otherwise the AGV is to reject the order"
        Assert.Equal(("hall3", "zoneSetId"), (e.Ref("zoneSetId"), e.Ref("field")));
        Assert.Contains("uses no zones", e.ErrorDescription, StringComparison.Ordinal);

        VehicleCapabilities zoned = s_caps with { ZoneSetId = "hall2" };
        Vda5050Error other = Assert.Single(zoned.Check(o, false));
        Assert.Contains("zone set hall2", other.ErrorDescription, StringComparison.Ordinal);
        o.ZoneSetId = "hall2";
        Assert.Empty(zoned.Check(o, false));
        o.ZoneSetId = "";
        Assert.Empty(s_caps.Check(o, false)); // empty: no zone set named

        // The state reports the vehicle's zone set (§6.10.6), and an order on it is taken.
        using (var h = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = zoned }))
        {
            Assert.Equal("hall2", h.Now.ZoneSetId);
            o.ZoneSetId = "hall2";
            Assert.Equal(OrderOutcome.Accepted, h.Vehicle.ReceiveOrder(o).Outcome);
            Assert.Contains(h.Vehicle.GetFactsheet().ProtocolFeatures.OptionalParameters, p => p.Parameter == "order.zoneSetId");
        }

        using var plain = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = s_caps });
        Assert.Null(plain.Now.ZoneSetId); // no zones: the field is left out
    }

    [Fact]
    public void AnEdgeLowerThanTheVehicle_IsAnOrderErrorNamingMaxHeight()
    {
        VehicleCapabilities caps = s_caps with { Height = 0.5 };
        Order o = Orders.Line("o", 0, (0, 0), (3, 0), (6, 0));
        o.Edges[1].MaxHeight = 0.45;
        Vda5050Error e = Assert.Single(caps.Check(o, false));
        Assert.Equal((ErrorTypes.OrderError, "e1", "maxHeight"), (e.ErrorType, e.Ref("edgeId"), e.Ref("field")));
        o.Edges[1].MaxHeight = 0.5;
        Assert.Empty(caps.Check(o, false));

        // The vehicle fills in its own height (Vda5050VehicleOptions.Height, mm) when the capabilities have none.
        using var h = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Height = 800, Capabilities = s_caps });
        o.Edges[1].MaxHeight = 0.7;
        OrderDecision d = h.Vehicle.ReceiveOrder(o);
        Assert.Equal(OrderOutcome.Rejected, d.Outcome);
        Assert.Equal("maxHeight", Assert.Single(d.Errors).Ref("field"));
    }

    [Theory]
    [InlineData("minHeight")]
    [InlineData("direction")]
    [InlineData("rotationAllowed")]
    [InlineData("maxRotationSpeed")]
    public void AnOptionalEdgeFieldTheVehicleCannotActOn_IsAnOrderErrorNamingIt(string field)
    {
        // §6.1.1: "the AGV is expected to act accordingly and cannot ignore the field. If the AGV cannot
        // process the message accordingly then the expected behavior is to communicate this within an
        // error message and to reject the order."
        Order o = Orders.Line("o", 0, (0, 0), (3, 0), (6, 0));
        Edge e1 = o.Edges[1];
        switch (field)
        {
            case "minHeight": e1.MinHeight = 0.2; break;
            case "direction": e1.Direction = "left"; break;
            case "rotationAllowed": e1.RotationAllowed = false; break;
            default: e1.MaxRotationSpeed = 0.5; break;
        }

        Vda5050Error e = Single(o);
        Assert.Equal(("e1", field), (e.Ref("edgeId"), e.Ref("field")));
        Assert.Contains("Edge e1", e.ErrorDescription, StringComparison.Ordinal);

        // Through the vehicle: refused, nothing taken, the error in the state; the factsheet does not offer the field.
        using var h = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = s_caps });
        OrderDecision d = h.Vehicle.ReceiveOrder(o);
        Assert.Equal(OrderOutcome.Rejected, d.Outcome);
        Assert.Equal(field, Assert.Single(d.Errors).Ref("field"));
        Assert.Equal("", h.Now.OrderId);
        Assert.Empty(h.Now.NodeStates);
        Assert.Contains(h.Now.Errors, x => x.ErrorType == ErrorTypes.OrderError && x.Ref("field") == field);
        Assert.DoesNotContain(h.Vehicle.GetFactsheet().ProtocolFeatures.OptionalParameters, p => p.Parameter == "order.edges." + field);
    }

    [Fact]
    public void OptionalEdgeFieldsTheVehicleActsOn_AreTaken_AndOfferedInTheFactsheet()
    {
        // length: the vehicle measures its own way; a corridor only allows leaving the path, which it never
        // does; rotationAllowed true asks nothing; an empty direction names none.
        Order o = Orders.Line("o", 0, (0, 0), (3, 0), (6, 0));
        foreach (Edge e in o.Edges)
        {
            e.Length = 3;
            e.Corridor = new Corridor { LeftWidth = 0.5, RightWidth = 0.5, CorridorRefPoint = "KINEMATICCENTER" };
            e.RotationAllowed = true;
            e.Direction = "";
        }

        Assert.Empty(s_caps.Check(o, false));
        using var h = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = s_caps });
        Assert.Equal(OrderOutcome.Accepted, h.Vehicle.ReceiveOrder(o).Outcome);
        IList<OptionalParameter> offered = h.Vehicle.GetFactsheet().ProtocolFeatures.OptionalParameters;
        Assert.Contains(offered, p => p.Parameter == "order.edges.length" && p.Support == "SUPPORTED");
        Assert.Contains(offered, p => p.Parameter == "order.edges.corridor" && p.Support == "SUPPORTED");
    }

    [Fact]
    public void TheState_ListsTheVehiclesMap_Enabled_WithItsVersion()
    {
        // §6.10.6 maps: "Array of map objects that are currently stored on the vehicle"; §6.7.2: the
        // mapId of agvPosition is the active map, and an empty array means no maps are available.
        using (var h = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = s_caps with { MapVersion = "7.2" } }))
        {
            AgvMap map = Assert.Single(h.Now.Maps!);
            Assert.Equal((Orders.Map, "7.2", "ENABLED"), (map.MapId, map.MapVersion, map.MapStatus));
            Assert.Equal(map.MapId, h.Now.AgvPosition!.MapId);
        }

        using var plain = new VehicleHarness(options: new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = s_caps });
        Assert.Equal("1", Assert.Single(plain.Now.Maps!).MapVersion);
        ArgumentException version = Assert.Throws<ArgumentException>(() => new Vda5050VehicleOptions { SerialNumber = "s", Capabilities = s_caps with { MapVersion = " " } }.ThrowIfInvalid());
        Assert.Contains("MapVersion", version.Message, StringComparison.Ordinal);
        ArgumentException id = Assert.Throws<ArgumentException>(() => new Vda5050VehicleOptions { SerialNumber = "s", Capabilities = s_caps with { MapId = "" } }.ThrowIfInvalid());
        Assert.Contains("MapId", id.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void InvalidZoneSetOrHeight_InTheOptions_IsRefusedNamingIt()
    {
        ArgumentException zone = Assert.Throws<ArgumentException>(() => new Vda5050VehicleOptions { SerialNumber = "s", Capabilities = s_caps with { ZoneSetId = "" } }.ThrowIfInvalid());
        Assert.Contains("ZoneSetId", zone.Message, StringComparison.Ordinal);
        ArgumentException height = Assert.Throws<ArgumentException>(() => new Vda5050VehicleOptions { SerialNumber = "s", Capabilities = s_caps with { Height = double.NaN } }.ThrowIfInvalid());
        Assert.Contains("Height", height.Message, StringComparison.Ordinal);
    }

    /// <summary>An S-curve from (0, 0) to (4, 1) m, degree 3, clamped: it starts and ends heading east.</summary>
    internal static Trajectory SCurve() => new()
    {
        Degree = 3,
        KnotVector = [0, 0, 0, 0, 0.5, 1, 1, 1, 1],
        ControlPoints =
        [
            new ControlPoint { X = 0, Y = 0 },
            new ControlPoint { X = 1.2, Y = 0 },
            new ControlPoint { X = 2, Y = 0.5 },
            new ControlPoint { X = 2.8, Y = 1 },
            new ControlPoint { X = 4, Y = 1, Weight = 1 },
        ],
    };

    [Fact]
    public void ATrajectoryFromNodeToNode_IsAccepted()
    {
        Order o = Orders.Line("o", 0, (0, 0), (4, 1));
        o.Edges[0].Trajectory = SCurve();
        o.Nodes[1].NodePosition!.Theta = 0; // it arrives heading east, along the curve's end tangent
        Assert.Empty(s_caps.Check(o, false));
    }

    public static TheoryData<string, Action<Trajectory>, string> BadTrajectories => new()
    {
        { "degree 4", t => t.Degree = 4, "degree is 4; this vehicle follows NURBS of degree 1, 2 or 3" },
        { "degree not whole", t => t.Degree = 2.5, "degree is 2.5" },
        { "knot vector too short", t => t.KnotVector.RemoveAt(0), "knot" },
        { "knots decreasing", t => t.KnotVector[4] = 1.5, "knot" },
        { "weight zero", t => t.ControlPoints[2].Weight = 0, "weight" },
        { "coordinate not finite", t => t.ControlPoints[1].X = double.NaN, "finite" },
        { "starts away from the start node", t => t.ControlPoints[0].Y = 0.5, "trajectory starts at (0, 0.5) m, 0.5 m from node n0" },
        { "ends away from the end node", t => t.ControlPoints[4].X = 5, "trajectory ends at (5, 1) m, 1 m from node n1" },
    };

    [Theory]
    [MemberData(nameof(BadTrajectories))]
    public void ATrajectoryTheVehicleCannotFollow_IsAnOrderErrorNamingTheEdgeAndTheField(string name, Action<Trajectory> spoil, string fragment)
    {
        Order o = Orders.Line("o", 0, (0, 0), (4, 1));
        o.Edges[0].Trajectory = SCurve();
        spoil(o.Edges[0].Trajectory!);
        Vda5050Error e = Single(o);
        Assert.Equal(("e0", "trajectory"), (e.Ref("edgeId"), e.Ref("field")));
        Assert.True(e.ErrorDescription!.Contains(fragment, StringComparison.Ordinal), $"{name}: {e.ErrorDescription}");
    }

    [Fact]
    public void AGlobalOrientationOnATrajectory_IsAnOrderErrorNamingOrientation()
    {
        Order o = Orders.Line("o", 0, (0, 0), (4, 1));
        o.Edges[0].Trajectory = SCurve();
        o.Edges[0].Orientation = 0;
        o.Edges[0].OrientationType = "GLOBAL";
        Vda5050Error e = Single(o);
        Assert.Equal(("e0", "orientation"), (e.Ref("edgeId"), e.Ref("field")));
    }

    [Fact]
    public void ANodeThetaTheTrajectoryCannotArriveWith_IsAnOrderError()
    {
        Order o = Orders.Line("o", 0, (0, 0), (4, 1));
        o.Edges[0].Trajectory = SCurve();
        o.Nodes[1].NodePosition!.Theta = Math.PI / 2;
        Vda5050Error e = Single(o);
        Assert.Equal(("n1", "e0"), (e.Ref("nodeId"), e.Ref("edgeId")));
        Assert.Contains("trajectory the vehicle heads 0 rad", e.ErrorDescription, StringComparison.Ordinal);
    }

    [Fact]
    public void UnknownNodeOrEdgeAction_IsAnOrderErrorNamingTheAction()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0));
        o.Nodes[1].Actions.Add(new VdaAction { ActionId = "a1", ActionType = "beamMeUp" });
        Vda5050Error e = Single(o);
        Assert.Equal(("a1", "beamMeUp", "n1"), (e.Ref("actionId"), e.Ref("actionType"), e.Ref("nodeId")));

        Order p = Orders.Line("p", 0, (0, 0), (3, 0));
        p.Edges[0].Actions.Add(new VdaAction { ActionId = "a2", ActionType = "beep" });
        Assert.Equal("e0", Single(p).Ref("edgeId"));

        var withWait = s_caps with { NodeActionTypes = new HashSet<string> { "beamMeUp" } };
        Assert.Empty(withWait.Check(o, false));
    }

    [Fact]
    public void ThetaTheVehicleCannotArriveWith_IsAnOrderError_TheOneItArrivesWithIsFine()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0), (3, 4));
        o.Nodes[2].NodePosition!.Theta = Math.PI / 2;  // arriving northwards: fine
        o.Nodes[1].NodePosition!.Theta = 0.05;          // arriving eastwards, within the default 0.1 rad
        Assert.Empty(s_caps.Check(o, false));

        o.Nodes[1].NodePosition!.Theta = Math.PI / 2;   // a corner the vehicle cannot turn on the spot
        Vda5050Error e = Single(o);
        Assert.Equal(("n1", "e0"), (e.Ref("nodeId"), e.Ref("edgeId")));

        o.Nodes[1].NodePosition!.AllowedDeviationTheta = Math.PI; // anything goes
        Assert.Empty(s_caps.Check(o, false));
    }

    [Fact]
    public void Orientation_ForwardAndBackwardAreDriven_SidewaysIsRefused()
    {
        Order o = Orders.Line("o", 0, (0, 0), (3, 0));
        o.Edges[0].Orientation = Math.PI;              // tangential: backwards
        o.Nodes[1].NodePosition!.Theta = Math.PI;      // so it arrives heading west
        Assert.Empty(s_caps.Check(o, false));

        o.Edges[0].Orientation = 0;
        o.Edges[0].OrientationType = "GLOBAL";          // east, along the edge: forwards
        o.Nodes[1].NodePosition!.Theta = 0;
        Assert.Empty(s_caps.Check(o, false));

        o.Edges[0].Orientation = Math.PI / 2;           // sideways
        Assert.Equal(("e0", "orientation"), (Single(o).Ref("edgeId"), Single(o).Ref("field")));
    }

    [Fact]
    public void ZeroLengthEdge_AndNonPositiveMaxSpeed_AreOrderErrors()
    {
        Order o = Orders.Line("o", 0, (1, 1), (1, 1));
        Assert.Equal("e0", Single(o).Ref("edgeId"));

        Order p = Orders.Line("p", 0, (0, 0), (1, 0));
        p.Edges[0].MaxSpeed = 0;
        Assert.Equal("maxSpeed", Single(p).Ref("field"));
    }

    [Fact]
    public void AnUpdatesStitchingNode_IsNotChecked()
    {
        Order o = Orders.Line("o", 1, (0, 0), (3, 0));
        o.Nodes[0].NodePosition!.MapId = "elsewhere";
        Assert.Empty(s_caps.Check(o, skipFirstNode: true));
        Assert.NotEmpty(s_caps.Check(o, skipFirstNode: false));
    }

    [Fact]
    public void IsWithin_UsesTheNodesDeviation_OrTheVehiclesOwn()
    {
        var node = new NodePosition { X = 1, Y = 1, MapId = Orders.Map, AllowedDeviationXY = 0.5 };
        Assert.True(s_caps.IsWithin(node, new VehiclePose(1.3, 1.3, 2, Orders.Map)));   // 0.42 m away, any heading
        Assert.False(s_caps.IsWithin(node, new VehiclePose(1.4, 1.4, 0, Orders.Map)));  // 0.57 m away
        Assert.False(s_caps.IsWithin(node, new VehiclePose(1, 1, 0, "other")));

        node.AllowedDeviationXY = 0;                                                     // the vehicle's 0.05 m
        Assert.True(s_caps.IsWithin(node, new VehiclePose(1.04, 1, 0, Orders.Map)));
        Assert.False(s_caps.IsWithin(node, new VehiclePose(1.06, 1, 0, Orders.Map)));

        node.Theta = Math.PI;
        node.AllowedDeviationTheta = 0.2;
        Assert.True(s_caps.IsWithin(node, new VehiclePose(1, 1, -Math.PI + 0.15, Orders.Map)));
        Assert.False(s_caps.IsWithin(node, new VehiclePose(1, 1, Math.PI - 0.25, Orders.Map)));
    }
}

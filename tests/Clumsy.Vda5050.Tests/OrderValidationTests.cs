using System.Text;
using System.Text.Json.Nodes;

namespace Clumsy.Vda5050.Tests;

/// <summary>§6.6: the schema check of incoming orders and the structural rules beyond it.</summary>
public sealed class OrderValidationTests
{
    private static Order Valid() => Orders.Line("o1", 0, 2, 0, (0, 0), (2, 0), (4, 0), (6, 0));

    private static Vda5050Error Single(Order order, string key, string value)
    {
        order.HeaderId = 41;
        IReadOnlyList<Vda5050Error> errors = OrderValidator.Validate(order);
        Vda5050Error e = Assert.Single(errors);
        Assert.Equal(ErrorTypes.ValidationError, e.ErrorType);
        Assert.Equal(ErrorLevel.Warning, e.ErrorLevel);
        AssertNamesOrder(e, order);
        Assert.Equal(value, e.Ref(key));
        return e;
    }

    internal static void AssertNamesOrder(Vda5050Error e, Order order)
    {
        Assert.Equal(order.HeaderId.ToString(System.Globalization.CultureInfo.InvariantCulture), e.Ref("headerId"));
        Assert.Equal("order", e.Ref("topic"));
        Assert.Equal(order.OrderId, e.Ref("orderId"));
        Assert.Equal(order.OrderUpdateId.ToString(System.Globalization.CultureInfo.InvariantCulture), e.Ref("orderUpdateId"));
        Assert.False(string.IsNullOrWhiteSpace(e.ErrorDescription));
    }

    [Fact]
    public void AWellFormedOrder_BaseThenHorizon_HasNoErrors()
    {
        Assert.Empty(OrderValidator.Validate(Valid()));
        Assert.Empty(OrderValidator.Validate(Orders.Line("single", 0, (1, 1)))); // one node, no edges
        Assert.Empty(OrderValidator.Validate(Orders.Line("later", 3, 2, 5, (0, 0), (1, 0), (2, 0)))); // sequenceIds 10, 11, 12, …
    }

    [Fact]
    public void NoNodes_IsAValidationError()
    {
        var o = new Order { OrderId = "o", HeaderId = 1 };
        Vda5050Error e = Assert.Single(OrderValidator.Validate(o));
        Assert.Equal(ErrorTypes.ValidationError, e.ErrorType);
        AssertNamesOrder(e, o);
    }

    [Fact]
    public void EdgeCountNotNodesMinusOne_IsAValidationError()
    {
        Order o = Valid();
        o.Edges.RemoveAt(2);
        o.HeaderId = 3;
        Vda5050Error e = Assert.Single(OrderValidator.Validate(o));
        Assert.Contains("one edge fewer", e.ErrorDescription, StringComparison.Ordinal);
        AssertNamesOrder(e, o);
    }

    [Fact]
    public void EdgeNotJoiningItsNeighbours_NamesTheEdge()
    {
        Order o = Valid();
        o.Edges[1].EndNodeId = "n3";
        Single(o, "edgeId", "e1");
    }

    [Fact]
    public void OddNodeSequenceId_NamesTheNode()
    {
        Order o = Orders.Line("o1", 0, (0, 0));
        o.Nodes[0].SequenceId = 3;
        Single(o, "nodeId", "n0");
    }

    [Fact]
    public void SequenceIdGap_NamesTheNodeOrEdge()
    {
        Order o = Valid();
        o.Nodes[2].SequenceId = 6;
        Assert.Equal("n2", Single(o, "nodeId", "n2").Ref("nodeId"));

        Order p = Valid();
        p.Edges[0].SequenceId = 3;
        Single(p, "edgeId", "e0");
    }

    [Fact]
    public void ReleasedAfterUnreleased_NamesIt()
    {
        Order o = Valid();       // n0 n1 released, e1 n2 e2 n3 horizon
        o.Nodes[3].Released = true;
        Single(o, "nodeId", "n3");
    }

    [Fact]
    public void ReleasedEdgeWithUnreleasedEndNode_NamesTheEdge()
    {
        Order o = Valid();
        o.Edges[1].Released = true; // n1 → n2, but n2 is horizon
        Vda5050Error e = Single(o, "edgeId", "e1");
        Assert.Contains("end node n2", e.ErrorDescription, StringComparison.Ordinal);
    }

    [Fact]
    public void UnreleasedFirstNode_IsAValidationError()
    {
        Order o = Orders.Line("o1", 0, 0, 0, (0, 0), (1, 0));
        Single(o, "nodeId", "n0");
    }

    [Fact]
    public void DuplicateActionIds_NameTheActionAndWhereItSits()
    {
        Order o = Valid();
        o.Nodes[1].Actions.Add(new VdaAction { ActionId = "a", ActionType = "wait" });
        o.Edges[0].Actions.Add(new VdaAction { ActionId = "a", ActionType = "wait" });
        Vda5050Error e = Single(o, "actionId", "a");
        Assert.Equal("e0", e.Ref("edgeId"));
    }

    [Fact]
    public void SeveralViolations_AreAllReported()
    {
        Order o = Valid();
        o.Nodes[3].Released = true;
        o.Edges[0].StartNodeId = "x";
        Assert.Equal(2, OrderValidator.Validate(o).Count);
    }

    [Theory]
    [InlineData("orderUpdateId", "\"1\"")]
    [InlineData("orderUpdateId", "-1")]
    [InlineData("nodes", "{}")]
    [InlineData("headerId", "1.5")]
    public void SchemaViolations_AreValidationErrors_WithTheReadableReferences(string field, string value)
    {
        JsonObject o = JsonNode.Parse(Vda5050Json.Serialize(new HeaderStamper("Clumsy", "sim1").Stamp(Valid(), "order")))!.AsObject();
        o["headerId"] = 12;
        o[field] = JsonNode.Parse(value);
        ParseResult<Order> r = Vda5050Json.ParseOrder(Encoding.UTF8.GetBytes(o.ToJsonString()));
        Assert.Null(r.Message);
        Assert.Equal(ErrorTypes.ValidationError, r.Error!.ErrorType);
        Assert.Equal(ErrorLevel.Warning, r.Error.ErrorLevel);
        Assert.Equal("order", r.Error.Ref("topic"));
        Assert.Equal("o1", r.Error.Ref("orderId"));
        if (field != "headerId")
        {
            Assert.Equal("12", r.Error.Ref("headerId"));
        }

        Assert.Contains("schema", r.Error.ErrorDescription, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("/nodes/0/sequenceId")]
    [InlineData("/edges/0/startNodeId")]
    [InlineData("/nodes/1/actions")]
    public void MissingRequiredFields_AreValidationErrors(string path)
    {
        Order order = Valid();
        JsonObject o = JsonNode.Parse(Vda5050Json.Serialize(new HeaderStamper("Clumsy", "sim1").Stamp(order, "order")))!.AsObject();
        string[] parts = path.Trim('/').Split('/');
        JsonNode parent = o;
        for (int i = 0; i < parts.Length - 1; i++)
        {
            parent = int.TryParse(parts[i], out int idx) ? parent[idx]! : parent[parts[i]]!;
        }

        parent.AsObject().Remove(parts[^1]);
        ParseResult<Order> r = Vda5050Json.ParseOrder(Encoding.UTF8.GetBytes(o.ToJsonString()));
        Assert.Equal(ErrorTypes.ValidationError, r.Error!.ErrorType);
        Assert.Contains(parts[^1], r.Error.ErrorDescription, StringComparison.Ordinal);
    }

    [Fact]
    public void BadBlockingType_AndNotJson_AreValidationErrors()
    {
        Order order = Valid();
        order.Nodes[1].Actions.Add(new VdaAction { ActionId = "a", ActionType = "wait" });
        string json = Vda5050Json.Serialize(order).Replace("\"NONE\"", "\"SOMETIMES\"", StringComparison.Ordinal);
        Assert.Equal(ErrorTypes.ValidationError, Vda5050Json.ParseOrder(Encoding.UTF8.GetBytes(json)).Error!.ErrorType);

        ParseResult<Order> garbage = Vda5050Json.ParseOrder("{\"orderId\": "u8);
        Assert.Equal(ErrorTypes.ValidationError, garbage.Error!.ErrorType);
        Assert.Equal("order", garbage.Error.Ref("topic"));
        Assert.Equal(ErrorTypes.ValidationError, Vda5050Json.ParseOrder("[1,2]"u8).Error!.ErrorType);
    }
}

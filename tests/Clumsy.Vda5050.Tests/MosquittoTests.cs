using System.Security.Authentication;
using System.Security.Cryptography.X509Certificates;
using System.Text.Json.Nodes;
using Clumsy.Sim;
using ClumsyCore;
using MQTTnet;
using MQTTnet.Adapter;
using Xunit.Sdk;

namespace Clumsy.Vda5050.Tests;

/// <summary>
/// End to end against a real mosquitto (Debian's, 2.0.11 here): each test starts its own broker on
/// 127.0.0.1 and a free port, with its own config (plain, or TLS from a private CA made at test
/// time, with a user and password), and stops it by its process id when done. The vehicle runs in
/// real time as in <see cref="MqttTests"/>; every wait is bounded and generous (a loaded machine),
/// nothing is timed. Without mosquitto these tests fail and say how to install it.
/// </summary>
public sealed class MosquittoTests : IDisposable
{
    private const string Prefix = "uagv/v2/Clumsy/sim1/";
    private const double Wait = 30;
    private readonly string _directory = Directory.CreateTempSubdirectory("clumsy-mosquitto-test-").FullName;
    private readonly string _password = $"pw-{Guid.NewGuid():N}";

    public void Dispose()
    {
        Directory.Delete(_directory, recursive: true);
    }

    [Fact]
    public async Task PlainMqtt_OnlineAndFactsheetRetained_AnOrderIsDriven_ACleanDisconnectLeavesOffline()
    {
        using Mosquitto broker = await Mosquitto.StartAsync();
        await WithBrokerLog(broker, async () =>
        {
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                var client = new Vda5050MqttClient(vehicle, new Vda5050MqttOptions { Port = broker.Port, VisualizationInterval = TimeSpan.FromMilliseconds(500) });
                try
                {
                    await client.StartAsync(Bounded().Token);

                    // The master connects after the vehicle: connection and factsheet reach it as retained messages.
                    await using Observer master = await Observer.ConnectAsync(broker.Port, Prefix + "#");
                    Seen online = await master.WaitFor(s => s.Last == "connection", Wait);
                    Assert.True(online.Retain);
                    Assert.Equal("ONLINE", (string?)Json(online)["connectionState"]);
                    Seen factsheet = await master.WaitFor(s => s.Last == "factsheet", Wait);
                    Assert.True(factsheet.Retain);

                    // (No state to wait for first: an idle vehicle published its state before this master subscribed, and the next comes with the order.)

                    Order order = Orders.Line("o1", 0, (0, 0), (1, 0));
                    await master.PublishAsync(Prefix + "order", Vda5050Json.Serialize(new HeaderStamper("Master", "mc").Stamp(order, "order")));
                    Seen accepted = await master.WaitFor(s => s.Last == "state" && (string?)Json(s)["orderId"] == "o1", Wait);
                    Assert.Equal("n0", (string?)Json(accepted)["lastNodeId"]);
                    Seen done = await master.WaitFor(s => s.Last == "state" && (string?)Json(s)["orderId"] == "o1" && (string?)Json(s)["lastNodeId"] == "n1" && !(bool)Json(s)["driving"]!, 60);
                    Assert.Empty(Json(done)["nodeStates"]!.AsArray());
                    Assert.Empty(Json(done)["edgeStates"]!.AsArray());
                    Assert.InRange(sim.TruePose.X, 980, 1020);
                    await master.WaitFor(s => s.Last == "visualization", Wait);
                    MqttTests.AssertWellFormed(master.Seen);

                    await client.DisposeAsync();
                    Seen offline = await master.WaitFor(s => s.Last == "connection" && (string?)Json(s)["connectionState"] == "OFFLINE", Wait);
                    SchemaAssert.Valid("connection", offline.Payload);
                    Assert.Equal((long)Json(online)["headerId"]! + 1, (long)Json(offline)["headerId"]!); // §6.4: +1 with each message sent
                    await using Observer late = await Observer.ConnectAsync(broker.Port, Prefix + "connection");
                    Seen retained = await late.WaitFor(s => s.Last == "connection", Wait);
                    Assert.True(retained.Retain);
                    Assert.Equal("OFFLINE", (string?)Json(retained)["connectionState"]);
                }
                finally
                {
                    await client.DisposeAsync();
                }
            }
        });
    }

    [Fact]
    public async Task AKilledConnection_LeavesTheWill_ConnectionBrokenRetained()
    {
        using Mosquitto broker = await Mosquitto.StartAsync();
        await WithBrokerLog(broker, async () =>
        {
            using var proxy = new CuttableProxy(broker.Port);
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                // No reconnect while the test looks: ONLINE again would replace the retained will.
                await using var client = new Vda5050MqttClient(vehicle, new Vda5050MqttOptions
                {
                    Port = proxy.Port,
                    ReconnectDelayMin = TimeSpan.FromMinutes(10),
                    ReconnectDelayMax = TimeSpan.FromMinutes(10),
                });
                await client.StartAsync(Bounded().Token);
                await using Observer master = await Observer.ConnectAsync(broker.Port, Prefix + "connection");
                Assert.Equal("ONLINE", (string?)Json(await master.WaitFor(s => s.Last == "connection", Wait))["connectionState"]);

                proxy.Cut();
                Seen broken = await master.WaitFor(s => (string?)Json(s)["connectionState"] == "CONNECTIONBROKEN", Wait);
                SchemaAssert.Valid("connection", broken.Payload);
                await using Observer late = await Observer.ConnectAsync(broker.Port, Prefix + "connection");
                Seen retained = await late.WaitFor(s => s.Last == "connection", Wait);
                Assert.True(retained.Retain);
                Assert.Equal("CONNECTIONBROKEN", (string?)Json(retained)["connectionState"]);
                Assert.Equal((long)Json(broken)["headerId"]!, (long)Json(retained)["headerId"]!);
                MqttTests.AssertWellFormed(master.Seen);
                await Until(() => client.Disconnects >= 1, "the vehicle's client did not notice the cut connection");
            }
        });
    }

    [Fact]
    public async Task Tls_WithThePrivateCa_ConnectsWithUserAndPassword_AndThePasswordShowsNowhere()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "broker");
        using Mosquitto broker = await Mosquitto.StartAsync(tls, ("agv", _password));
        await WithBrokerLog(broker, async () =>
        {
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                // As the CLI will: --broker mqtts://agv:…@127.0.0.1:PORT --ca FILE
                Vda5050MqttOptions options = Vda5050MqttOptions.FromBrokerUri(BrokerUri(broker, _password)).WithCaCertificateFile(tls.CaFile)
                    with
                { VisualizationInterval = TimeSpan.FromMilliseconds(500) };
                Assert.True(options.UseTls);
                var client = new Vda5050MqttClient(vehicle, options);
                try
                {
                    await client.StartAsync(Bounded().Token);
                    Assert.True(client.IsConnected);

                    await using Observer master = await Observer.ConnectAsync(TlsMaster(broker, tls.CaFile, _password), Prefix + "#");
                    Seen online = await master.WaitFor(s => s.Last == "connection", Wait);
                    Assert.True(online.Retain);
                    Assert.Equal("ONLINE", (string?)Json(online)["connectionState"]);
                    Assert.True((await master.WaitFor(s => s.Last == "factsheet", Wait)).Retain);
                    await master.PublishAsync(Prefix + "order", Vda5050Json.Serialize(new HeaderStamper("Master", "mc").Stamp(Orders.Line("tls1", 0, (0, 0), (0.5, 0)), "order")));
                    await master.WaitFor(s => s.Last == "state" && (string?)Json(s)["orderId"] == "tls1", Wait);
                    await master.WaitFor(s => s.Last == "visualization", Wait);
                    MqttTests.AssertWellFormed(master.Seen);

                    await client.DisposeAsync();
                    await master.WaitFor(s => s.Last == "connection" && (string?)Json(s)["connectionState"] == "OFFLINE", Wait);

                    AssertNoPassword(options.ToString(), "the options' ToString");
                    AssertNoPassword(Vda5050Json.Serialize(vehicle.GetState()), "the state");
                    Assert.All(master.Seen, s => AssertNoPassword(s.Payload, $"a message on {s.Topic}"));
                    Assert.Contains("agv", broker.Log, StringComparison.Ordinal); // the broker logged the user: its log is the one that matters
                    AssertNoPassword(broker.Log, "mosquitto's log");
                }
                finally
                {
                    await client.DisposeAsync();
                }
            }
        });
    }

    [Fact]
    public async Task Tls_WithoutTheCa_OrWithAnotherCa_IsRefusedWithACertificateError_AndWrongOrNoCredentialsAreRefused_NoPasswordInAnyMessage()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "broker");
        MosquittoTls other = TestCertificates.Write(_directory, "other");
        using Mosquitto broker = await Mosquitto.StartAsync(tls, ("agv", _password));
        await WithBrokerLog(broker, async () =>
        {
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                // No CA: the machine's roots do not know the private CA, and validation is not switched off.
                Vda5050MqttOptions noCa = Vda5050MqttOptions.FromBrokerUri(BrokerUri(broker, _password));
                AuthenticationException untrusted = await RefusedAsync<AuthenticationException>(vehicle, noCa);
                Assert.Contains("certificate is not trusted", untrusted.Message, StringComparison.Ordinal);
                Assert.Contains("chain", untrusted.Message, StringComparison.Ordinal);
                Assert.Contains("CaCertificateFile (--ca FILE)", untrusted.Message, StringComparison.Ordinal);
                Assert.Contains($"127.0.0.1:{broker.Port}", untrusted.Message, StringComparison.Ordinal);

                // Another CA: refused too, and the message names the CA file that was given.
                AuthenticationException wrongCa = await RefusedAsync<AuthenticationException>(vehicle, noCa.WithCaCertificateFile(other.CaFile));
                Assert.Contains(other.CaFile, wrongCa.Message, StringComparison.Ordinal);
                Assert.Contains("certificate is not trusted", wrongCa.Message, StringComparison.Ordinal);

                // The right CA and a wrong password: the broker refuses; neither password is in what is thrown.
                string wrong = $"wrong-{Guid.NewGuid():N}";
                MqttConnectingFailedException badLogin = await RefusedAsync<MqttConnectingFailedException>(vehicle, Vda5050MqttOptions.FromBrokerUri(BrokerUri(broker, wrong)).WithCaCertificateFile(tls.CaFile));
                Assert.Contains($"The broker 127.0.0.1:{broker.Port} refused the connection", badLogin.Message, StringComparison.Ordinal);
                Assert.Contains("Check the user name and password", badLogin.Message, StringComparison.Ordinal);
                Assert.DoesNotContain(wrong, badLogin.ToString(), StringComparison.Ordinal);
                Assert.DoesNotContain("agv", badLogin.Message, StringComparison.Ordinal); // not even the user name

                // No credentials at all: refused, and the message says the broker wants some.
                MqttConnectingFailedException anonymous = await RefusedAsync<MqttConnectingFailedException>(vehicle, new Vda5050MqttOptions { Port = broker.Port, UseTls = true }.WithCaCertificateFile(tls.CaFile));
                Assert.Contains("It wants a user name and password", anonymous.Message, StringComparison.Ordinal);

                foreach (Exception e in new Exception[] { untrusted, wrongCa, badLogin, anonymous })
                {
                    AssertNoPassword(e.ToString(), $"the exception {e.GetType().Name}");
                }

                AssertNoPassword(broker.Log, "mosquitto's log");
                Assert.DoesNotContain(wrong, broker.Log, StringComparison.Ordinal);
            }
        });
    }

    [Fact]
    public async Task Tls_APrivateCaWhoseIntermediatePublishesNoCrl_IsRefusedForRevocation_UnlessRevocationIsNotChecked()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "chain", intermediate: true);
        using Mosquitto broker = await Mosquitto.StartAsync(tls, ("agv", _password));
        await WithBrokerLog(broker, async () =>
        {
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                Vda5050MqttOptions options = Vda5050MqttOptions.FromBrokerUri(BrokerUri(broker, _password)).WithCaCertificateFile(tls.CaFile);
                AuthenticationException revocation = await RefusedAsync<AuthenticationException>(vehicle, options);
                Assert.Contains("RevocationStatusUnknown", revocation.Message, StringComparison.Ordinal);
                Assert.Contains("CheckCertificateRevocation = false", revocation.Message, StringComparison.Ordinal);
                AssertNoPassword(revocation.ToString(), "the exception");

                // Knowingly without the revocation check: the chain to the CA, the dates and the name still hold.
                await using var client = new Vda5050MqttClient(vehicle, options with { CheckCertificateRevocation = false });
                await client.StartAsync(Bounded().Token);
                await using Observer master = await Observer.ConnectAsync(TlsMaster(broker, tls.CaFile, _password, checkRevocation: false), Prefix + "connection");
                Seen online = await master.WaitFor(s => s.Last == "connection", Wait);
                Assert.Equal("ONLINE", (string?)Json(online)["connectionState"]);
                AssertNoPassword(broker.Log, "mosquitto's log");
            }
        });
    }

    [Fact]
    public async Task ALargeOrder_ReachesTheVehicle_AndIsAnswered()
    {
        // About 0.7 MB (3,000 nodes) through a real broker: nothing on the way (the sockets, the schema
        // check, the state that lists every node and edge) keeps an order of that size from being taken.
        (double X, double Y)[] points = [.. Enumerable.Range(0, 3000).Select(i => (i * 0.5, 0.0))];
        string payload = Vda5050Json.Serialize(new HeaderStamper("Master", "mc").Stamp(Orders.Line("big", 0, points), "order"));
        Assert.InRange(payload.Length, 600_000, 2_000_000);
        using Mosquitto broker = await Mosquitto.StartAsync();
        await WithBrokerLog(broker, async () =>
        {
            using Vda5050Vehicle vehicle = NewVehicle(out SimulatedVehicle sim);
            using (sim)
            {
                var client = new Vda5050MqttClient(vehicle, new Vda5050MqttOptions { Port = broker.Port });
                try
                {
                    await client.StartAsync(Bounded().Token);
                    await using Observer master = await Observer.ConnectAsync(broker.Port, Prefix + "state");
                    await master.PublishAsync(Prefix + "order", payload);
                    Seen accepted = await master.WaitFor(s => (string?)Json(s)["orderId"] == "big", Wait);
                    Assert.Equal("n0", (string?)Json(accepted)["lastNodeId"]);
                    Assert.Equal(2999, Json(accepted)["nodeStates"]!.AsArray().Count);
                    Assert.Equal(2999, Json(accepted)["edgeStates"]!.AsArray().Count);
                    Assert.Empty(Json(accepted)["errors"]!.AsArray());
                }
                finally
                {
                    await client.DisposeAsync();
                }
            }
        });
    }

    /// <summary>A client with <paramref name="options"/> must fail to start with <typeparamref name="T"/>; it is disposed after.</summary>
    private static async Task<T> RefusedAsync<T>(Vda5050Vehicle vehicle, Vda5050MqttOptions options)
        where T : Exception
    {
        var client = new Vda5050MqttClient(vehicle, options with { ClientId = $"refused-{Guid.NewGuid():N}" });
        try
        {
            return await Assert.ThrowsAnyAsync<T>(() => client.StartAsync(Bounded().Token));
        }
        finally
        {
            await client.DisposeAsync();
        }
    }

    private static Uri BrokerUri(Mosquitto broker, string password) =>
        new($"mqtts://agv:{Uri.EscapeDataString(password)}@127.0.0.1:{broker.Port}");

    private static MqttClientOptions TlsMaster(Mosquitto broker, string caFile, string password, bool checkRevocation = true)
    {
        var ca = new X509Certificate2Collection();
        ca.ImportFromPemFile(caFile);
        return new MqttClientOptionsBuilder()
            .WithTcpServer("127.0.0.1", broker.Port)
            .WithClientId($"master-{Guid.NewGuid():N}")
            .WithCredentials("agv", password)
            .WithTlsOptions(o => o.UseTls().WithTargetHost("127.0.0.1").WithTrustChain(ca).WithRevocationMode(checkRevocation ? X509RevocationMode.Online : X509RevocationMode.NoCheck))
            .Build();
    }

    private void AssertNoPassword(string text, string where) =>
        Assert.False(text.Contains(_password, StringComparison.Ordinal), $"the broker password appears in {where}");

    private static Vda5050Vehicle NewVehicle(out SimulatedVehicle sim)
    {
        // Real time on a loaded machine: the watchdog waits 5 s, as in MqttTests (these tests are about the transport).
        sim = new SimulatedVehicle("sim1", DriveClock.RealTime) { Timeout = TimeSpan.FromSeconds(5) };
        return new Vda5050Vehicle(sim, new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = new VehicleCapabilities { MapId = Orders.Map } });
    }

    private static JsonNode Json(Seen s) => JsonNode.Parse(s.Payload)!;

    /// <summary>A bound for one connection attempt (MQTTnet's own timeout is longer).</summary>
    private static CancellationTokenSource Bounded() => new(TimeSpan.FromSeconds(Wait));

    private static async Task Until(Func<bool> condition, string message)
    {
        DateTime end = DateTime.UtcNow.AddSeconds(Wait);
        while (!condition())
        {
            Assert.True(DateTime.UtcNow < end, $"{message} within {Wait} s");
            await Task.Delay(20);
        }
    }

    /// <summary>Runs the test; a failure carries the broker's log (which never holds the password: the TLS tests check that).</summary>
    private static async Task WithBrokerLog(Mosquitto broker, Func<Task> test)
    {
        try
        {
            await test();
        }
        catch (Exception e) when (e is not XunitException || !e.Message.Contains("--- mosquitto", StringComparison.Ordinal))
        {
            throw new XunitException($"{e.GetType().Name}: {e.Message}\n--- mosquitto (pid {broker.BrokerProcessId}, port {broker.Port}) ---\n{broker.Log}", e);
        }
    }
}

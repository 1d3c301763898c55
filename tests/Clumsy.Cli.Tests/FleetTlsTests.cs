using System.Globalization;
using System.Security.Cryptography.X509Certificates;
using System.Text.Json.Nodes;
using Clumsy.Sim.Cli;
using MQTTnet;

namespace Clumsy.Vda5050.Tests;

/// <summary>The fleet command on a TLS broker with a private CA (<c>--ca</c>), against a real mosquitto.</summary>
public sealed class FleetTlsTests : IDisposable
{
    private readonly string _directory = Directory.CreateTempSubdirectory("clumsy-fleet-tls-").FullName;
    private readonly string _password = $"pw-{Guid.NewGuid():N}";

    public void Dispose() => Directory.Delete(_directory, recursive: true);

    [Fact]
    public async Task Fleet_OnAnMqttsBrokerWithItsPrivateCa_GoesOnlineAndOffline_AndPrintsNoPassword()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "broker");
        using Mosquitto broker = await Mosquitto.StartAsync(tls, ("agv", _password));
        string uri = string.Create(CultureInfo.InvariantCulture, $"mqtts://agv:{_password}@127.0.0.1:{broker.Port}");
        using var stop = new CancellationTokenSource();
        var output = new StringWriter();
        var error = new StringWriter();
        Task<int> run = Task.Run(() => MissionCli.Run(["fleet", "--broker", uri, "--ca", tls.CaFile, "--vehicles", "1", "--watchdog-ms", "5000"], output, error, cancellation: stop.Token));
        try
        {
            var ca = new X509Certificate2Collection();
            ca.ImportFromPemFile(tls.CaFile);
            MqttClientOptions master = new MqttClientOptionsBuilder()
                .WithTcpServer("127.0.0.1", broker.Port)
                .WithClientId($"master-{Guid.NewGuid():N}")
                .WithCredentials("agv", _password)
                .WithTlsOptions(o => o.UseTls().WithTargetHost("127.0.0.1").WithTrustChain(ca))
                .Build();
            await using Observer observer = await Observer.ConnectAsync(master, "uagv/v2/Clumsy/sim1/connection");
            await observer.WaitFor(s => (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "ONLINE", 60);
            await stop.CancelAsync();
            int exit = await run.WaitAsync(TimeSpan.FromSeconds(60));
            Assert.True(exit == 0, $"exit {exit}: {error}");
            await observer.WaitFor(s => (string?)JsonNode.Parse(s.Payload)!["connectionState"] == "OFFLINE", 30);
        }
        finally
        {
            await stop.CancelAsync();
        }

        Assert.DoesNotContain(_password, output.ToString(), StringComparison.Ordinal);
        Assert.DoesNotContain(_password, error.ToString(), StringComparison.Ordinal);
        Assert.Equal("", error.ToString());
    }

    [Fact]
    public void Ca_WithoutAnMqttsBroker_OrAMissingFile_IsRefusedWithExitCode2()
    {
        var error = new StringWriter();
        Assert.Equal(2, MissionCli.Run(["fleet", "--ca", "/nonexistent/ca.pem"], new StringWriter(), error));
        Assert.Contains("--ca is for a TLS broker", error.ToString(), StringComparison.Ordinal);

        error = new StringWriter();
        string missing = Path.Combine(_directory, "missing-ca.pem");
        Assert.Equal(2, MissionCli.Run(["fleet", "--broker", $"mqtts://agv:{_password}@127.0.0.1:8883", "--ca", missing], new StringWriter(), error));
        Assert.Contains(missing, error.ToString(), StringComparison.Ordinal);
        Assert.DoesNotContain(_password, error.ToString(), StringComparison.Ordinal);
    }
}

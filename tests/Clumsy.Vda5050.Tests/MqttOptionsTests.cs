using System.Security.Cryptography;
using Clumsy.Sim;
using ClumsyCore;
using MQTTnet;

namespace Clumsy.Vda5050.Tests;

/// <summary>The broker URI, the private CA file and the password's absence from what the options show; no broker needed.</summary>
public sealed class MqttOptionsTests : IDisposable
{
    private readonly string _directory = Directory.CreateTempSubdirectory("clumsy-mqtt-options-").FullName;

    public void Dispose() => Directory.Delete(_directory, recursive: true);

    [Fact]
    public void FromBrokerUri_Mqtts_TakesHostPortTlsAndTheDecodedCredentials()
    {
        Vda5050MqttOptions o = Vda5050MqttOptions.FromBrokerUri(new Uri("mqtts://fleet%40plant:p%3Ass%40w0rd@broker.plant.example:18883"));
        Assert.Equal(("broker.plant.example", 18883, true), (o.Host, o.Port, o.UseTls));
        Assert.Equal(("fleet@plant", "p:ss@w0rd"), (o.Username, o.Password));
        Assert.Null(o.CaCertificateFile);
        o.ThrowIfInvalid();
    }

    [Theory]
    [InlineData("mqtts://broker", 8883, true)]
    [InlineData("mqtt://broker", 1883, false)]
    [InlineData("mqtt://broker:1884", 1884, false)]
    public void FromBrokerUri_DefaultPortsFollowTheScheme_NoCredentials(string uri, int port, bool tls)
    {
        Vda5050MqttOptions o = Vda5050MqttOptions.FromBrokerUri(new Uri(uri));
        Assert.Equal(("broker", port, tls, (string?)null, (string?)null), (o.Host, o.Port, o.UseTls, o.Username, o.Password));
    }

    [Fact]
    public void FromBrokerUri_AnotherScheme_IsRefused_WithoutThePasswordInTheMessage()
    {
        ArgumentException e = Assert.Throws<ArgumentException>(() => Vda5050MqttOptions.FromBrokerUri(new Uri("http://agv:s3cret-value@broker:1883")));
        Assert.Contains("mqtts://", e.Message, StringComparison.Ordinal);
        Assert.DoesNotContain("s3cret-value", e.ToString(), StringComparison.Ordinal);
    }

    [Fact]
    public void ToString_ShowsTheOptions_ButNotThePassword()
    {
        var o = new Vda5050MqttOptions { Host = "broker", UseTls = true, Username = "agv", Password = "s3cret-value" };
        string text = o.ToString();
        Assert.DoesNotContain("s3cret-value", text, StringComparison.Ordinal);
        Assert.Contains("Password = ***", text, StringComparison.Ordinal);
        Assert.Contains("Username = agv", text, StringComparison.Ordinal);
        Assert.Contains("Host = broker", text, StringComparison.Ordinal);
        Assert.Contains("CheckCertificateRevocation = True", text, StringComparison.Ordinal);
        Assert.Contains("Password = ,", new Vda5050MqttOptions().ToString(), StringComparison.Ordinal);
    }

    [Fact]
    public void WithCaCertificateFile_APemCa_IsKept_AndLoads()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "ca");
        Vda5050MqttOptions o = new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(tls.CaFile);
        Assert.Equal(tls.CaFile, o.CaCertificateFile);
        var certificates = o.LoadCaCertificates()!;
        Assert.Single(certificates);
        Assert.Contains("Clumsy test CA ca", certificates[0].Subject, StringComparison.Ordinal);
        certificates[0].Dispose();
        Assert.Null(new Vda5050MqttOptions().LoadCaCertificates());
    }

    [Fact]
    public void WithCaCertificateFile_Missing_IsRefusedNamingTheFile()
    {
        string path = Path.Combine(_directory, "nope.pem");
        ArgumentException e = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(path));
        Assert.Contains($"'{path}' does not exist", e.Message, StringComparison.Ordinal);
        Assert.Equal(nameof(Vda5050MqttOptions.CaCertificateFile), e.ParamName);
        ArgumentException inMissingDir = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(Path.Combine(_directory, "no", "ca.pem")));
        Assert.Contains("does not exist", inMissingDir.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void WithCaCertificateFile_ADirectory_IsRefusedAsUnreadable()
    {
        // (A file without read permission cannot be shown here: CI runs as root, who reads everything.)
        ArgumentException e = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(_directory));
        Assert.Contains($"'{_directory}' is a directory", e.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("text", "hello, this is not a certificate\n")]
    [InlineData("empty", "")]
    [InlineData("key", null)]
    public void WithCaCertificateFile_NoCertificateInIt_IsRefusedNamingTheFile(string name, string? content)
    {
        string path = Path.Combine(_directory, name + ".pem");
        if (content is null)
        {
            using var key = ECDsa.Create();
            content = key.ExportPkcs8PrivateKeyPem(); // a PEM file, but a key
        }

        File.WriteAllText(path, content);
        ArgumentException e = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(path));
        Assert.Contains($"'{path}' holds no certificate", e.Message, StringComparison.Ordinal);
        Assert.Contains("BEGIN CERTIFICATE", e.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void WithCaCertificateFile_ABrokenCertificateBlock_IsRefusedNamingTheFile()
    {
        string path = Path.Combine(_directory, "broken.pem");
        File.WriteAllText(path, "-----BEGIN CERTIFICATE-----\nTUlJQnJva2Vu\n-----END CERTIFICATE-----\n");
        ArgumentException e = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { UseTls = true }.WithCaCertificateFile(path));
        Assert.Contains($"'{path}'", e.Message, StringComparison.Ordinal);
        Assert.Contains("cannot be decoded", e.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void ACaWithoutTls_IsRefused_NotIgnored()
    {
        MosquittoTls tls = TestCertificates.Write(_directory, "ca");
        ArgumentException viaMethod = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions().WithCaCertificateFile(tls.CaFile));
        Assert.Contains("TLS is off", viaMethod.Message, StringComparison.Ordinal);
        ArgumentException viaInit = Assert.Throws<ArgumentException>(() => new Vda5050MqttOptions { CaCertificateFile = tls.CaFile }.ThrowIfInvalid());
        Assert.Contains("mqtts://", viaInit.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData(false)]
    [InlineData(true)]
    public void TheClient_GivesItsSocketRoomForABurst_PlainOrTls(bool tls)
    {
        // MQTTnet's default (8 KiB, which on Linux also stops the kernel from growing the buffer) held a
        // burst of messages for seconds: a receiving socket that small drops loopback segments, and each
        // is resent after a retransmission timeout.
        using var sim = new SimulatedVehicle("sim1", DriveClock.RealTime);
        using var vehicle = new Vda5050Vehicle(sim, new Vda5050VehicleOptions { SerialNumber = "sim1" });
        var client = new Vda5050MqttClient(vehicle, new Vda5050MqttOptions { Host = "broker.plant.example", Port = 18883, UseTls = tls });
        MqttClientOptions options = client.ConnectOptions(new Connection { ConnectionState = ConnectionState.ConnectionBroken });
        var tcp = Assert.IsType<MqttClientTcpOptions>(options.ChannelOptions);
        Assert.Equal(Vda5050MqttClient.SocketBufferSize, tcp.BufferSize);
        Assert.True(Vda5050MqttClient.SocketBufferSize >= 256 * 1024, "room for a burst of states or a large order");
        Assert.Equal(tls, tcp.TlsOptions.UseTls);
        Assert.Equal("broker.plant.example:18883", tcp.RemoteEndpoint?.ToString()?.Replace("Unspecified/", "", StringComparison.Ordinal));
    }

    [Fact]
    public void TheClient_ReadsTheCaFileWhenMade_AndRefusesAMissingOne()
    {
        using var sim = new SimulatedVehicle("sim1", DriveClock.RealTime);
        using var vehicle = new Vda5050Vehicle(sim, new Vda5050VehicleOptions { SerialNumber = "sim1" });
        string path = Path.Combine(_directory, "gone.pem");
        ArgumentException e = Assert.Throws<ArgumentException>(() => new Vda5050MqttClient(vehicle, new Vda5050MqttOptions { UseTls = true, CaCertificateFile = path }));
        Assert.Contains(path, e.Message, StringComparison.Ordinal);
    }
}
